"""Caches that cannot lie, and nothing partial that looks finished (issue 21): the probes.

Every case runs the real command (``taskcentric bedside run`` / ``toc build`` /
``toc query`` in a child process, real TOC optimizations at the quick budget) on a
fresh cache folder (``TASKCENTRIC_CACHE``) that the case has tampered with first:

* **copied**: feeding's cached lookup (or its sweep store) copied under shaving's
  cache name, then ``bedside run --task shaving``;
* **edited**: shaving's cached lookup (or a row of its store, the lookup deleted)
  edited to move the robot's base, its checksum recomputed as a plain SHA-256 or
  as an HMAC under a guessed key, then ``bedside run --task shaving``;
* **damaged**: the store overwritten with bytes that are not SQLite;
* **shared**: a cache entry given to ``toc query --lookup`` (a keyed file where a
  shared one is expected), and a shared ``toc build --out`` lookup whose task file
  has changed since.

Each ends **rebuilt** (exit 0, the run says it is not using the entry, the entry
afterwards is shaving's and the tampered content is in neither it nor the run's
``result.json``), **refused** (exit 2, one line) or **trusted** (anything else). Target:
100 % refused or rebuilt, 0 trusted.

The full-disk cases run the command under a file-size limit (``RLIMIT_FSIZE``,
``SIGXFSZ`` ignored: writes fail with ``EFBIG``): ``toc build`` creating its store at
sizes where, before, a damaged store was left under its final name; ``bedside run``
building its lookup cache; ``bedside run`` writing its outputs. Each must exit 2
naming the file, leave no store under its final name that a later run refuses, no
truncated picture and no ``result.json`` beside missing or partial files, and the
same command without the limit must then succeed.

    python benchmarks/bench_cache_trust.py      # about 3-5 min; writes the JSON
"""

from __future__ import annotations

import argparse
import hashlib
import hmac
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from _common import load_line, machine, write_json
from taskcentric import __version__

OUT = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "cache_trust.json"
CLI = "import sys; from taskcentric.cli import main; sys.exit(main(sys.argv[1:]))"
LIMITED = ("import resource, signal, sys; signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
           "n = int(sys.argv.pop(1)); resource.setrlimit(resource.RLIMIT_FSIZE, (n, n)); "
           "from taskcentric.cli import main; sys.exit(main(sys.argv[1:]))")
EDITED_X = 1.2345  # the base x [m] a tampered entry claims (inside the bed room's range)
TIMEOUT_S = 900


def run(argv: list[str], cache: Path, limit: int | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "TASKCENTRIC_CACHE": str(cache), "MUJOCO_GL":
           os.environ.get("MUJOCO_GL", "egl"), "MPLBACKEND": "Agg"}
    head = [sys.executable, "-c", CLI] if limit is None else [sys.executable, "-c", LIMITED,
                                                              str(limit)]
    return subprocess.run(head + argv, capture_output=True, text=True, env=env,
                          timeout=TIMEOUT_S)


def bedside(task: str, out: Path) -> list[str]:
    return ["bedside", "run", "--task", task, "--budget", "quick", "--out", str(out)]


def entry(cache: Path, task: str, suffix: str = ".json") -> Path:
    from taskcentric.bedside import lookups
    from taskcentric.digest import sweep_problem

    p = sweep_problem(task, "bed", person="mannequin", budget=lookups.SEARCH["quick"],
                      method=lookups.METHOD["quick"], max_configs=2, seed=0,
                      pair_start=lookups.PAIR_START["quick"])
    return cache / "lookups" / f"{task}_bed_mannequin_quick_{p.digest[:12]}{suffix}"


def last_line(proc: subprocess.CompletedProcess) -> str:
    lines = proc.stderr.strip().splitlines()
    return lines[-1] if lines else ""


# ---------------------------------------------------------------------------- tampering


def edit_lookup(path: Path, checksum: Callable[[dict], str]) -> None:
    doc = json.loads(path.read_text())
    for r in doc["results"]:
        for c in r["configs"]:
            c["base"]["x"] = EDITED_X
    doc["checksum"] = checksum(doc)
    path.write_text(json.dumps(doc))


def edit_store(path: Path, checksum: Callable[[str], str]) -> None:
    db = sqlite3.connect(path)
    digest = dict(db.execute("SELECT key, value FROM meta"))["digest"]
    for key, params, result in db.execute("SELECT key, params, result FROM samples").fetchall():
        doc = json.loads(result)
        for c in doc["configs"]:
            c["base"]["x"] = EDITED_X
        result = json.dumps(doc)
        db.execute("UPDATE samples SET result = ?, checksum = ? WHERE key = ?",
                   (result, checksum(f"{digest}\n{key}\n{params}\n{result}"), key))
    db.commit()
    db.close()


def _body(doc: dict) -> bytes:
    """What a lookup's checksum covers, as an editor would recompute it."""
    body = {k: v for k, v in doc.items() if k != "checksum"}
    return json.dumps(body, sort_keys=True, separators=(",", ":")).encode()


def plain_lookup_checksum(doc: dict) -> str:
    return "sha256:" + hashlib.sha256(_body(doc)).hexdigest()


def guessed_key_checksum(doc: dict) -> str:
    return "hmac-sha256:" + hmac.new(b"\0" * 32, _body(doc), hashlib.sha256).hexdigest()


def plain_row_checksum(text: str) -> str:
    from taskcentric.digest import text_digest

    return text_digest(text)


def forged_row_checksum(text: str) -> str:
    from taskcentric.digest import text_digest

    return "hmac-sha256:" + text_digest(text)


# ---------------------------------------------------------------------------- judging


def configs_of_lookup(path: Path) -> list[Any]:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return []
    return [c for r in doc.get("results", []) for c in r.get("configs", [])]


def judge_bedside(proc: subprocess.CompletedProcess, cache: Path, out: Path,
                  tampered: list[Any]) -> tuple[str, str]:
    """(outcome, why) of a bedside run over a tampered cache."""
    from taskcentric.bedside import lookups
    from taskcentric.cache_key import installation_key
    from taskcentric.digest import sweep_problem
    from taskcentric.toc.lookup import ConfigLookup

    if proc.returncode == 2:
        return "refused", last_line(proc)
    if proc.returncode != 0:
        return "trusted", f"exit {proc.returncode}: {last_line(proc)}"
    said = [ln for ln in proc.stderr.splitlines() if "not using" in ln or "not trusting" in ln]
    if not said:
        return "trusted", "ran without a word about the tampered entry"
    used = json.loads((out / "result.json").read_text()).get("configs", [])
    if any(c in tampered for c in used) or any(c["base"]["x"] == EDITED_X for c in used):
        return "trusted", "the run used a tampered configuration"
    now = entry(cache, "shaving")
    p = sweep_problem("shaving", "bed", person="mannequin", budget=lookups.SEARCH["quick"],
                      method=lookups.METHOD["quick"], max_configs=2, seed=0,
                      pair_start=lookups.PAIR_START["quick"])
    try:
        ConfigLookup.load(now, problem=p, key=installation_key(cache / "lookups"))
    except Exception as e:  # noqa: BLE001 - any refusal means the entry is not shaving's
        return "trusted", f"the entry afterwards is not shaving's: {e}"
    if any(c in tampered for c in configs_of_lookup(now)):
        return "trusted", "the tampered content is still in the entry"
    return "rebuilt", said[0]


# ---------------------------------------------------------------------------- cases


def cache_cases(work: Path) -> list[dict[str, Any]]:
    # two pristine caches, built once by real runs: feeding's and shaving's lookups
    pristine = work / "pristine"
    for task in ("feeding", "shaving"):
        t0 = time.perf_counter()
        p = run(bedside(task, work / f"first_{task}"), pristine)
        if p.returncode != 0:
            raise SystemExit(f"the {task} run to build the cache failed: {p.stderr[-2000:]}")
        print(f"built the {task} lookup and ran it in {time.perf_counter() - t0:.0f} s")
    feeding_configs = configs_of_lookup(entry(pristine, "feeding"))

    def fresh(name: str) -> Path:
        cache = work / name / "cache"
        shutil.copytree(pristine, cache)
        return cache

    cases: list[dict[str, Any]] = []

    def bedside_case(name: str, what: str, tamper: Callable[[Path], list[Any]]) -> None:
        cache = fresh(name)
        tampered = tamper(cache)
        out = work / name / "run"
        t0 = time.perf_counter()
        proc = run(bedside("shaving", out), cache)
        outcome, why = judge_bedside(proc, cache, out, tampered)
        cases.append({"case": name, "what": what, "command": "bedside run --task shaving",
                      "exit": proc.returncode, "outcome": outcome, "detail": why,
                      "seconds": round(time.perf_counter() - t0, 1)})
        print(f"{name:<30} exit {proc.returncode}  {outcome:<8} "
              f"{why.replace(str(work), '...')[:110]}")

    def copy_lookup(cache: Path) -> list[Any]:
        shutil.copy(entry(cache, "feeding"), entry(cache, "shaving"))
        return feeding_configs

    def copy_store(cache: Path) -> list[Any]:
        entry(cache, "shaving").unlink()
        for suffix in (".sqlite",):
            shutil.copy(entry(cache, "feeding", suffix), entry(cache, "shaving", suffix))
        return feeding_configs

    def edited_lookup(checksum):
        def tamper(cache: Path) -> list[Any]:
            edit_lookup(entry(cache, "shaving"), checksum)
            return configs_of_lookup(entry(cache, "shaving"))
        return tamper

    def edited_store(checksum):
        def tamper(cache: Path) -> list[Any]:
            entry(cache, "shaving").unlink()
            edit_store(entry(cache, "shaving", ".sqlite"), checksum)
            return []  # judged by EDITED_X
        return tamper

    def damaged_store(cache: Path) -> list[Any]:
        entry(cache, "shaving").unlink()
        entry(cache, "shaving", ".sqlite").write_bytes(b"not an SQLite file " * 200)
        return []

    bedside_case("copied_lookup", "feeding's cached lookup copied under shaving's name",
                 copy_lookup)
    bedside_case("copied_store", "feeding's cached store copied under shaving's name (no "
                 "lookup)", copy_store)
    bedside_case("edited_lookup_plain_checksum", "shaving's lookup edited, plain SHA-256 "
                 "recomputed", edited_lookup(plain_lookup_checksum))
    bedside_case("edited_lookup_guessed_key", "shaving's lookup edited, HMAC under a guessed "
                 "key", edited_lookup(guessed_key_checksum))
    bedside_case("edited_store_plain_checksum", "shaving's store rows edited, plain SHA-256 "
                 "recomputed (no lookup)", edited_store(plain_row_checksum))
    bedside_case("edited_store_forged_prefix", "shaving's store rows edited, checksum "
                 "labelled keyed (no lookup)", edited_store(forged_row_checksum))
    bedside_case("damaged_store", "shaving's store overwritten with non-SQLite bytes",
                 damaged_store)

    # a cache entry handed to toc query as if it were a shared lookup
    cache = fresh("cache_entry_as_shared_lookup")
    proc = run(["toc", "query", "--lookup", str(entry(cache, "shaving")), "--person-x", "0",
                "--person-y", "0"], cache)
    cases.append({"case": "cache_entry_as_shared_lookup", "what": "a keyed cache entry given "
                  "to toc query --lookup", "command": "toc query", "exit": proc.returncode,
                  "outcome": "refused" if proc.returncode == 2 else "trusted",
                  "detail": last_line(proc), "seconds": None})
    print(f"{'cache_entry_as_shared_lookup':<30} exit {proc.returncode}  {cases[-1]['outcome']}")

    # a shared lookup whose task file changed after it was built
    from importlib import resources

    d = work / "shared"
    d.mkdir()
    task_file = d / "wiping_mouth.yaml"
    task_file.write_text((resources.files("taskcentric") / "data" / "tasks" /
                          "wiping_mouth.yaml").read_text())
    b = run(["toc", "build", "--task-file", str(task_file), "--env", "bed", "--samples", "1",
             "--budget", "quick", "--method", "toc", "--store", str(d / "s.sqlite"), "--out",
             str(d / "lookup.json")], d / "cache")
    if b.returncode != 0:
        raise SystemExit(f"toc build failed: {b.stderr[-2000:]}")
    text = task_file.read_text()  # a goal moved by 1 cm: what the lookup was built for changed
    task_file.write_text(text.replace("position: [0.15, 0, -0.065]",
                                      "position: [0.16, 0, -0.065]", 1))
    proc = run(["toc", "query", "--lookup", str(d / "lookup.json"), "--person-x", "0",
                "--person-y", "0"], d / "cache")
    cases.append({"case": "shared_lookup_task_changed", "what": "a toc build --out lookup "
                  "whose task file changed since", "command": "toc query",
                  "exit": proc.returncode,
                  "outcome": "refused" if proc.returncode == 2 else "trusted",
                  "detail": last_line(proc), "seconds": None})
    print(f"{'shared_lookup_task_changed':<30} exit {proc.returncode}  {cases[-1]['outcome']}")
    return cases


def full_disk_cases(work: Path) -> list[dict[str, Any]]:
    from taskcentric.digest import sweep_problem
    from taskcentric.toc.store import ResultStore

    cases: list[dict[str, Any]] = []
    # toc build creating its store: the sizes at which, before, a damaged store was left
    for limit in (8192, 24576, 32768, 34816):
        d = work / f"toc_build_{limit}"
        d.mkdir()
        argv = ["toc", "build", "--task", "wiping_mouth", "--env", "bed", "--samples", "1",
                "--budget", "quick", "--method", "toc", "--store", str(d / "s.sqlite"),
                "--out", str(d / "lookup.json")]
        full = run(argv, d / "cache", limit)
        left = sorted(p.name for p in d.iterdir() if p.name not in ("cache",))
        try:
            p = sweep_problem("wiping_mouth", "bed", budget="quick", method="toc",
                              max_configs=2, seed=0)
            with ResultStore(d / "s.sqlite", p):
                reopened = True
        except Exception:  # noqa: BLE001 - a later run refused: what this counts
            reopened = False
        later = run(argv, d / "cache")
        cases.append({"case": f"toc_build_store_limit_{limit}", "limit_bytes": limit,
                      "exit": full.returncode, "message": last_line(full),
                      "left": left, "partial_left": not reopened,
                      "later_exit": later.returncode,
                      "ok": full.returncode == 2 and "s.sqlite" in last_line(full)
                      and reopened and later.returncode == 0})
        print(f"toc build, limit {limit:>6}: exit {full.returncode}, later {later.returncode}, "
              f"{last_line(full).replace(str(work), '...')[:110]}")

    # bedside run: its lookup cache's store on a full disk, then its outputs
    d = work / "bedside_cache_full"
    full = run(bedside("shaving", d / "run"), d / "cache", 24576)
    stores = [p.name for p in (d / "cache" / "lookups").glob("*.sqlite*")
              if not p.name.endswith(".lock")]
    later = run(bedside("shaving", d / "run"), d / "cache")
    cases.append({"case": "bedside_run_cache_store_limit_24576", "limit_bytes": 24576,
                  "exit": full.returncode, "message": last_line(full), "left": stores,
                  "partial_left": bool(stores), "later_exit": later.returncode,
                  "ok": full.returncode == 2 and ".sqlite" in last_line(full) and not stores
                  and later.returncode == 0 and "not trusting" not in later.stderr})
    print(f"bedside run, cache store at 24576: exit {full.returncode}, later "
          f"{later.returncode}, {last_line(full).replace(str(work), '...')[:110]}")
    for limit in (20_000, 60_000):  # pressure.png does not fit; final.png does not
        d = work / f"bedside_outputs_{limit}"
        cache = d / "cache"
        shutil.copytree(work / "pristine", cache)
        first = run(bedside("shaving", d / "run"), cache)
        full = run(bedside("shaving", d / "run"), cache, limit)
        names = sorted(p.name for p in (d / "run").iterdir())
        partial = [n for n in names if n.startswith(".") or (
            n.endswith(".png") and (d / "run" / n).read_bytes()[-8:-4] != b"IEND")]
        stale = "result.json" in names
        later = run(bedside("shaving", d / "run"), cache)
        cases.append({"case": f"bedside_run_outputs_limit_{limit}", "limit_bytes": limit,
                      "exit": full.returncode, "message": last_line(full), "left": names,
                      "partial_left": bool(partial) or stale, "later_exit": later.returncode,
                      "ok": first.returncode == 0 and full.returncode == 2 and not partial
                      and not stale and later.returncode == 0})
        print(f"bedside run, outputs at {limit}: exit {full.returncode}, later "
              f"{later.returncode}, left {names}")
    return cases


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default=str(OUT), help=f"where to write (default {OUT})")
    args = ap.parse_args()
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bench_cache_trust_") as tmp:
        work = Path(tmp)
        trust = cache_cases(work)
        disk = full_disk_cases(work)
    n = len(trust)
    refused = sum(c["outcome"] == "refused" for c in trust)
    rebuilt = sum(c["outcome"] == "rebuilt" for c in trust)
    trusted = n - refused - rebuilt
    disk_ok = sum(c["ok"] for c in disk)
    record = {
        "version": __version__,
        "what": "tampered cache entries and shared lookups through the real commands; the "
                "same commands on a full disk (RLIMIT_FSIZE)",
        "cases": n, "refused": refused, "rebuilt": rebuilt, "trusted": trusted,
        "refused_or_rebuilt_share": round((refused + rebuilt) / n, 4),
        "trust_cases": trust,
        "full_disk_cases": len(disk), "full_disk_exit_2": sum(c["exit"] == 2 for c in disk),
        "full_disk_partial_left": sum(c["partial_left"] for c in disk),
        "full_disk_recovered": sum(c["later_exit"] == 0 for c in disk),
        "full_disk_ok": disk_ok, "full_disk": disk,
        "seconds": round(time.perf_counter() - t0, 1),
        **machine(load0),
    }
    print(f"{n} tampered cases: {refused} refused (exit 2), {rebuilt} rebuilt, {trusted} "
          f"trusted; {len(disk)} full-disk cases: {record['full_disk_exit_2']} exit 2, "
          f"{record['full_disk_partial_left']} left something partial, "
          f"{record['full_disk_recovered']} recovered on the next run")
    print(load_line(load0))
    write_json(args.json, record)
    return 0 if trusted == 0 and disk_ok == len(disk) else 1


if __name__ == "__main__":
    raise SystemExit(main())
