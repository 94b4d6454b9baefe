"""Every confirmation figure of docs/PROTOCOL.md against issue 22's targets, beside the
development figure, read from the committed study folders (no recomputation).

    python benchmarks/bench_confirmation.py [--docs docs] [--json docs/benchmarks/confirmation.json]

Chapter 2: the default method (toc_robust) >= 93 % pooled on each confirmation seed and
every (room, task) pair >= 85 %. Chapter 3: the randomized full system >= 95 % on each
confirmation seed, Table 3.1 full 9/9, the fault matrix 0 safety violations. Chapter 4:
execution >= 90 % pooled under the model gap for every built-in participant, mean arm
fraction dressed >= 0.9. A folder not yet run is reported as missing, not as met.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

from taskcentric.protocol import MODEL_GAP_SEED, protocol

DEFAULT = "toc_robust"


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def chapter2(folder: Path) -> dict | None:
    if not (folder / "pooled.json").is_file():
        return None
    pooled = json.loads((folder / "pooled.json").read_text())[DEFAULT]
    pairs = [r for r in _rows(folder / "results.csv") if r["method"] == DEFAULT]
    low = min(pairs, key=lambda r: float(r["success_rate"]))
    return {"pooled": pooled["success_rate"], "pooled_original_code": pooled.get(
        "success_original_code"), "pairs": len(pairs), "lowest_pair": f"{low['env']} {low['task']}",
        "lowest_pair_success": float(low["success_rate"]),
        "toc_pooled": json.loads((folder / "pooled.json").read_text())["toc"]["success_rate"],
        "met": pooled["success_rate"] >= 0.93 and float(low["success_rate"]) >= 0.85}


def chapter3(folder: Path) -> dict | None:
    if not (folder / "randomized.csv").is_file():
        return None
    rand = {(r["task"], r["condition"]): r for r in _rows(folder / "randomized.csv")}
    full = rand[("all", "full")]
    t31 = {r["condition"]: r for r in _rows(folder / "table_3_1.csv")}
    faults = _rows(folder / "faults.csv")
    home = _rows(folder / "home.csv")
    violations = sum(int(r["safety_violations"]) for r in faults)
    ok31 = t31["full"]["successes"] == t31["full"]["trials"]
    return {"randomized_full": float(full["success_rate"]),
            "randomized_full_ci": [float(full["ci_low"]), float(full["ci_high"])],
            "randomized_trials": int(full["trials"]),
            "table_3_1_full": f"{t31['full']['successes']}/{t31['full']['trials']}",
            "home": f"{sum(r['success'] == 'True' for r in home)}/{len(home)}",
            "fault_runs": len(faults), "safety_violations": violations,
            "met": float(full["success_rate"]) >= 0.95 and ok31 and violations == 0}


def chapter4(folder: Path) -> dict | None:
    if not (folder / "model_gap.csv").is_file():
        return None
    rows = _rows(folder / "model_gap.csv")
    pooled = {r["participant"]: r for r in rows if r["perturbation"] == "pooled"}
    trials = _rows(folder / "model_gap_trials.csv")
    fr = [float(r["arm_fraction"]) for r in trials]
    per = {n: {"success": float(r["success_rate"]), "trials": int(r["trials"]),
               "arm_fraction": float(r["arm_fraction_mean"])} for n, r in pooled.items()}
    mean_fraction = sum(fr) / len(fr)
    return {"seed": MODEL_GAP_SEED, "participants": per, "trials": len(trials),
            "success_all_trials": sum(r["success"] == "True" for r in trials) / len(trials),
            "arm_fraction_mean": mean_fraction,
            "met": all(v["success"] >= 0.90 for v in per.values()) and mean_fraction >= 0.9}


READERS = {"chapter2": chapter2, "chapter3": chapter3}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--docs", default="docs")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    docs = Path(a.docs)
    out: dict = {}
    for study, read in READERS.items():
        p = protocol(study)
        out[study] = {"development": {"seed": p.development_seeds[0],
                                      **(read(docs / p.development_folder) or {})},
                      "confirmation": {}}
        for c in p.confirmations:
            res = read(docs / c.folder)
            out[study]["confirmation"][c.seed] = res if res else "not run"
    out["chapter4"] = {"confirmation": chapter4(docs / "chapter4") or "not run"}
    print(json.dumps(out, indent=1))
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
