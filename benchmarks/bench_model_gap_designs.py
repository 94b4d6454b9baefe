"""Compare execution designs under the Chapter 4 model gap on a *development* seed.

    python benchmarks/bench_model_gap_designs.py --designs model,near35 \\
        --participants male_50th --perturbations gown_size,arm_motion_10deg \\
        --trials-each 6 --seed 404 --workers 1 --out out/model_gap_designs

Each design is a controller setting (``DESIGNS``); each runs the same draws
(``dressing.model_gap.jobs``: the same seed gives every design the same perturbed
people, gowns and cloth) into ``OUT/<design>/`` (resumable), and the summary of all
designs is printed and written to ``OUT/designs.json``. The seed must not be one of
the protocol's confirmation seeds: designs are chosen here, and confirmed elsewhere.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from taskcentric.dressing import model_gap as mg
from taskcentric.dressing.execution import ControllerParams
from taskcentric.protocol import PROTOCOLS

DESIGNS = {
    "model": ControllerParams(),
    "near35": dataclasses.replace(ControllerParams(), distance_target=0.035),
    "near40": dataclasses.replace(ControllerParams(), distance_target=0.040),
    "track": dataclasses.replace(ControllerParams(), lateral_tracking=True),
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", default="model,near35")
    ap.add_argument("--participants", default=None)
    ap.add_argument("--perturbations", default=",".join(mg.PERTURBATIONS))
    ap.add_argument("--trials-each", type=int, default=10)
    ap.add_argument("--trials-all", type=int, default=20)
    ap.add_argument("--seed", type=int, default=404)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--plans", default="docs/chapter4/plans")
    ap.add_argument("--out", default="out/model_gap_designs")
    a = ap.parse_args()
    confirming = {c.seed for p in PROTOCOLS.values() for c in p.confirmations}
    if a.seed in confirming:
        print(f"--seed {a.seed} is a confirmation seed of docs/PROTOCOL.md: choose designs "
              "on another", file=sys.stderr)
        return 2
    names = a.participants.split(",") if a.participants else None
    plans = mg.load_study_plans(a.plans, names)
    perts = a.perturbations.split(",")
    out: dict = {"seed": a.seed, "perturbations": perts, "designs": {}}
    for name in a.designs.split(","):
        info = mg.run_model_gap(plans, Path(a.out) / name, seed=a.seed,
                                trials_each=a.trials_each, trials_all=a.trials_all,
                                workers=a.workers, perturbations=perts,
                                controller=DESIGNS[name], progress=mg.print_progress)
        out["designs"][name] = {"controller": dataclasses.asdict(DESIGNS[name]),
                                "summary": info["summary"]}
        for row in info["summary"]:
            print(f"{name:8} {row['participant']:14} {row['perturbation']:18} "
                  f"{100 * row['success_rate']:5.1f} % of {row['trials']:3}  arm "
                  f"{row['arm_fraction_mean']:.3f}")
    Path(a.out).mkdir(parents=True, exist_ok=True)
    (Path(a.out) / "designs.json").write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
