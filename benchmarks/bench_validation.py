"""Schema validation time of every built-in file (issue 12: <= 5 ms added per file).

    python benchmarks/bench_validation.py --json docs/benchmarks/validation.json [--repeats 200]

For each built-in task, person, room and robot file, in-process on one core:

* ``parse``: reading the file and the safe YAML parse (what loading costs anyway);
* ``validate``: the pydantic schema alone (``schemas.common.validate``);
* ``load``: the whole loader (parse, schema, the checks across fields, conversion to
  the dataclasses), with its cache cleared;

and reports medians [ms]. What validation adds is ``load - parse`` (the schema
and the cross-field checks; the conversion was there before). The target is
``load - parse <= 5 ms`` for every file.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from importlib import resources  # noqa: E402
from pathlib import Path  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402
from taskcentric.fileio import read_yaml  # noqa: E402
from taskcentric.schemas import model  # noqa: E402
from taskcentric.schemas.common import validate  # noqa: E402

FOLDERS = {"task": "tasks", "person": "people", "room": "rooms", "robot": "robots"}
TARGET_MS = 5.0


def _loader(fmt: str):
    if fmt == "task":
        from taskcentric.tasks.spec import _load_task_cached

        return lambda p: (_load_task_cached.cache_clear(), _load_task_cached(str(p)))
    if fmt == "person":
        from taskcentric.models.human import load_person

        return load_person
    if fmt == "room":
        from taskcentric.models.room import load_room

        return load_room
    from taskcentric.models import robot as robot_mod

    def load(p):
        robot_mod._load_robot_cached.cache_clear()
        return robot_mod.load_robot(str(p))

    return load


def _median_ms(fn, repeats: int) -> float:
    for _ in range(5):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    rows = []
    for fmt, folder in FOLDERS.items():
        schema = model(fmt)
        load = _loader(fmt)
        files = sorted(p for p in (resources.files("taskcentric") / "data" / folder).iterdir()
                       if p.name.endswith(".yaml"))
        for p in files:
            path = Path(str(p))
            data = read_yaml(path)
            parse = _median_ms(lambda: read_yaml(path), args.repeats)  # noqa: B023
            val = _median_ms(lambda: validate(schema, data, str(path)), args.repeats)  # noqa: B023
            full = _median_ms(lambda: load(path), args.repeats)  # noqa: B023
            rows.append({"format": fmt, "file": f"{folder}/{path.name}", "parse_ms": parse,
                         "validate_ms": val, "load_ms": full, "added_ms": full - parse})
    w = max(len(r["file"]) for r in rows)
    print(f"{'file':<{w}}  parse  validate  load  added [ms, median of {args.repeats}]")
    for r in rows:
        print(f"{r['file']:<{w}}  {r['parse_ms']:5.2f}  {r['validate_ms']:8.3f}  "
              f"{r['load_ms']:4.2f}  {r['added_ms']:5.2f}")
    worst = max(rows, key=lambda r: r["added_ms"])
    ok = worst["added_ms"] <= TARGET_MS
    print(f"largest addition: {worst['added_ms']:.2f} ms ({worst['file']}); target <= "
          f"{TARGET_MS:g} ms: {'met' if ok else 'MISSED'}")
    if args.json:
        out = {"version": __version__, "repeats": args.repeats, "target_ms": TARGET_MS,
               "max_added_ms": worst["added_ms"], "rows": rows,
               "command": "python benchmarks/bench_validation.py " + " ".join(argv or sys.argv[1:])}
        write_json(args.json, out)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
