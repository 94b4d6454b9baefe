"""The feasibility classifier's designs on both held-out sets: shipped (D) and gated (F).

    python benchmarks/bench_feasibility_designs.py
        [--store docs/dressing/feasibility/simulations.jsonl]
        [--json docs/dressing/feasibility/bench_designs.json] [--seeds 5]

D is the shipped model (:func:`taskcentric.dressing.feasibility.load_feasibility`: the
MLP heads on the 730 training poses). F first asks the exact tool-arm check
(:mod:`taskcentric.dressing.toolgate`): a pose whose tool hits the arm (before the
elbow, for the forearm head) is infeasible, as the pull's outcome rule decides before
any cloth moves; the learned head, chosen by 5-fold CV as the campaign does, is trained
on the training poses the check lets through. Both are scored on the campaign's two
held-out sets (``test``: 150 poses; ``test2``: 300, simulated after F was chosen from
the first set's errors, so F's ``test2`` figure is its unbiased one) and pooled. The
check is also compared with every recorded simulation's MuJoCo verdict, and timed.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from _common import load_line, machine, write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402


def gate(rows) -> tuple[dict[str, tuple[bool, bool]], float]:
    """(forearm hit, whole-arm hit) by simulation key, and seconds per pose."""
    from taskcentric.dressing.feasibility import PARTICIPANT, SIDE, variants
    from taskcentric.dressing.participant import load_participant
    from taskcentric.dressing.policy import sleeve_trajectory
    from taskcentric.dressing.toolgate import first_hit

    person = load_participant(PARTICIPANT)
    vs = variants()
    out = {}
    t0 = time.perf_counter()
    for r in rows:
        v = vs[r["variant"]]
        arm = person.pose(SIDE, r["q"])
        tr = sleeve_trajectory(arm, "whole_arm", v.offset)
        h = first_hit(arm, tr, v.params)
        s_elbow = float(np.linalg.norm(tr.waypoints[1].position - tr.waypoints[0].position))
        out[r["key"]] = (h <= s_elbow, math.isfinite(h))
    return out, (time.perf_counter() - t0) / max(1, len(rows))


def gate_of(hits: dict[str, tuple[bool, bool]], rows) -> tuple[np.ndarray, np.ndarray]:
    """The forearm and whole-arm hits (n,) of ``rows``."""
    g = np.array([hits[r["key"]] for r in rows], bool).reshape(-1, 2)
    return g[:, 0], g[:, 1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", default="docs/dressing/feasibility/simulations.jsonl")
    ap.add_argument("--json", default="docs/dressing/feasibility/bench_designs.json")
    ap.add_argument("--seeds", type=int, default=5, help="refits of F's head (seed 0: CV)")
    args = ap.parse_args()
    load0 = os.getloadavg()

    from taskcentric.dressing.feasibility import LearnedClassifier, load_feasibility
    from taskcentric.dressing.feasibility_store import Store, arrays, rows_of

    store = Store(args.store)
    sims = [r for r in store.sims.values() if r.get("stable", True)]
    hits, per_pose = gate(sims)  # every recorded simulation: the rows below are among them
    gf_all, gw_all = gate_of(hits, sims)
    rec_w = np.array([bool(r["tool_collision"]) for r in sims])
    rec_f = np.array([r["forearm_reason"] == "tool_collision" for r in sims])
    agreement = {"simulations": len(sims), "whole_agree": int((gw_all == rec_w).sum()),
                 "forearm_agree": int((gf_all == rec_f).sum()),
                 "seconds_per_pose": round(per_pose, 5)}
    print(f"tool-arm check vs MuJoCo: {agreement}")

    train_tasks = [t for k, ts in store.plans.items() if k == "initial" or k.startswith("round")
                   for t in ts]
    tr = rows_of(store, train_tasks)
    q, yf, yw = arrays(tr)
    g_f, g_w = gate_of(hits, tr)
    shipped = load_feasibility()
    sets = {k: rows_of(store, store.plans.get(k, [])) for k in ("test", "test2")}
    sets["pooled"] = sets["test"] + sets["test2"]
    out: dict = {"D": {}, "F": {}}
    for head, subtask, y, g in (("forearm", "forearm", yf, g_f), ("whole", "whole_arm", yw, g_w)):
        heads = []
        for seed in range(args.seeds):
            heads.append(LearnedClassifier(model="auto" if seed == 0 else "mlp",
                                           seed=seed).fit(q[~g], y[~g]))
        out["F"][head] = {"model": heads[0].model_, "training_poses": int((~g).sum())}
        out["D"][head] = {}
        for name, rows in sets.items():
            qt, tf, tw = arrays(rows)
            yt = tf if head == "forearm" else tw
            tgf, tgw = gate_of(hits, rows)
            tg = tgf if head == "forearm" else tgw
            d = shipped.feasible(subtask, qt)
            out["D"][head][name] = {"n": len(rows), "correct": int((d == yt).sum()),
                                    "accuracy": round(float((d == yt).mean()), 4)}
            accs = []
            for c in heads:
                pred = np.zeros(len(qt), bool)
                pred[~tg] = c.predict(qt[~tg])
                accs.append(float((pred == yt).mean()))
            out["F"][head][name] = {"n": len(rows), "correct": int(round(accs[0] * len(rows))),
                                    "accuracy": round(accs[0], 4),
                                    "accuracy_other_seeds": [round(a, 4) for a in accs[1:]]}
            dacc = out["D"][head][name]["accuracy"]
            print(f"{head:8s} {name:7s} n={len(rows):3d}  D {100 * dacc:.1f} %  F "
                  f"{100 * accs[0]:.1f} % (seeds {100 * min(accs):.1f}-{100 * max(accs):.1f} %)")
    write_json(args.json, {"benchmark": "feasibility_designs", "store": args.store,
                           "tool_arm_check": agreement, "designs": out, "target": 0.95,
                           "version": __version__, **machine(load0)})
    print(load_line(load0))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
