"""Every confirmation figure of docs/PROTOCOL.md against issue 22's targets, beside the
development figure, read from the committed study folders (no recomputation).

    python benchmarks/bench_confirmation.py [--docs docs] [--json docs/benchmarks/confirmation.json]

Chapter 2: the default method (toc_robust) >= 93 % pooled on each confirmation seed and
every (room, task) pair >= 85 %. Chapter 3: the randomized full system >= 95 % on each
confirmation seed, Table 3.1 full 9/9, the fault matrix 0 safety violations. Chapter 4:
execution >= 90 % pooled under the model gap for every built-in participant, mean arm
fraction dressed >= 0.9. A folder not yet run is reported as missing, not as met. Each
folder is read, and judged, by its study report's own functions.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from taskcentric.protocol import protocol


def chapter2(folder: Path) -> dict | None:
    """The Chapter 2 report's own reading of a folder (``study_report.read_run_figures``)."""
    from taskcentric.evaluation.study_report import read_run_figures

    f = read_run_figures(folder, label="", seed=0)
    if not f.found:
        return None
    low, t = f.lowest_pair, f.targets()
    return {"pooled": f.default_pooled, "pooled_original_code": f.default_pooled_original,
            "pairs": len(f.default_pairs or {}),
            "lowest_pair": f"{low.env} {low.task}" if low else None,
            "lowest_pair_success": low.success if low else None, "toc_pooled": f.toc_pooled,
            "met": bool(t.pooled_met and t.every_pair_met)}


def chapter3(folder: Path) -> dict | None:
    """The Chapter 3 report's own reading of a folder (``bedside.study.headline_figures``)."""
    from taskcentric.bedside.study import headline_figures, read_tables

    if not (folder / "randomized.csv").is_file():
        return None
    h = headline_figures(read_tables(folder))
    k, n, lo, hi = h.randomized or (0, 0, float("nan"), float("nan"))
    return {"randomized_full": k / n if n else None, "randomized_full_ci": [lo, hi],
            "randomized_trials": n,
            "table_3_1_full": f"{h.full[0]}/{h.full[1]}" if h.full else None,
            "home": f"{h.home[0]}/{h.home[1]}" if h.home else None,
            "fault_runs": h.faults[0] if h.faults else 0,
            "safety_violations": h.faults[1] if h.faults else None,
            "unmet": h.unmet(), "met": not h.unmet()}


def chapter4(folder: Path) -> dict | None:
    """The Chapter 4 report's reading of a folder (``dressing.study.read_model_gap``: the
    model-gap trials, matched-model trials left out) against the report's targets."""
    from taskcentric.dressing.study import (
        ARM_FRACTION_TARGET,
        EXECUTION_TARGET,
        read_model_gap,
    )

    run = read_model_gap(folder)
    if run is None or not run.trials:
        return None
    per: dict[str, dict] = {}
    for t in run.trials:
        p = per.setdefault(t["participant"], {"k": 0, "trials": 0, "fractions": []})
        p["k"] += t["success"]
        p["trials"] += 1
        p["fractions"].append(t["arm_fraction"])
    out = {n: {"success": p["k"] / p["trials"], "trials": p["trials"],
               "arm_fraction": sum(p["fractions"]) / p["trials"]} for n, p in per.items()}
    fr = [t["arm_fraction"] for t in run.trials]
    mean_fraction = sum(fr) / len(fr)
    return {"seed": run.seed, "participants": out, "trials": len(run.trials),
            "success_all_trials": sum(t["success"] for t in run.trials) / len(run.trials),
            "arm_fraction_mean": mean_fraction,
            "met": all(v["success"] >= EXECUTION_TARGET for v in out.values())
            and mean_fraction >= ARM_FRACTION_TARGET}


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
