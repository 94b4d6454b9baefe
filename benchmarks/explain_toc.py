"""Why the dissertation's TOC falls short under the original code's error model, per task.

    python benchmarks/explain_toc.py --store docs/chapter2_paper/study.sqlite \\
        --out docs/chapter2_paper/toc_margins.md [--below 0.906]

For every ``toc`` row of a Chapter 2 study store whose success under the original
code's error model (no base error) is below ``--below``, on the exact models:

* whether the chosen configurations reach every goal with the person exactly where
  estimated (no error at all);
* the person's *margin*: how far the person can move from the estimate along +x,
  -x (along the bed or the chair's depth), +y, -y (across) before some goal is
  lost (5 mm steps, up to 25 cm), against the error's sigma in that direction
  (x 2.5 cm, y 5 cm); a margin of m sigma alone loses about 2 Phi(-m) of the
  trials along that axis;
* the same for the default method's (``toc_robust``) row of the same pair.

Writes a markdown table; prints it too.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
from pathlib import Path

import numpy as np

STEP, MAX = 0.005, 0.25


def margins(scene, task, configs, nominal: dict[str, float]) -> dict[str, float]:
    from taskcentric.toc.scoring import TocScorer

    scorer = TocScorer(scene, task)

    def all_reached(offset: dict[str, float]) -> bool:
        scorer.uncontrollable = {**nominal, **{k: nominal[k] + v for k, v in offset.items()}}
        reached = np.zeros(task.n_goals, dtype=bool)
        for c in configs:
            reached |= scorer.score_config(c).reached
        return bool(reached.all())

    out = {"nominal": all_reached({})}
    for axis in ("x", "y"):
        name = f"person/offset_{axis}"
        for sign, label in ((1, "+"), (-1, "-")):
            d = 0.0
            while d < MAX and all_reached({name: sign * (d + STEP)}):
                d += STEP
            out[f"{label}{axis}"] = d
    return out


def main(argv: list[str] | None = None) -> int:
    from taskcentric.models.scene import Scene
    from taskcentric.tasks import load_task
    from taskcentric.toc.result import config_from_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", required=True)
    ap.add_argument("--out")
    ap.add_argument("--below", type=float, default=0.906)
    a = ap.parse_args(argv)
    db = sqlite3.connect(f"file:{a.store}?mode=ro", uri=True)
    rows = {}
    for (res,) in db.execute("SELECT result FROM samples"):
        r = json.loads(res)
        if "method" in r:  # not the correlation figure's entry
            rows[(r["env"], r["task"], r["method"])] = r
    lines = ["| room | task | method | configs | success | no base error | reaches all, "
             "no error | margin +x / -x [cm] (sigma 2.5) | margin +y / -y [cm] (sigma 5) |",
             "|---|---|---|---|---|---|---|---|---|"]
    scenes: dict[str, Scene] = {}
    for (env, task, method), r in sorted(rows.items()):
        if method != "toc" or np.mean(r["success_original_code"]) >= a.below:
            continue
        for m in ("toc", "toc_robust"):
            row = rows.get((env, task, m))
            if row is None:
                continue
            scene = scenes.setdefault(env, Scene(env, variant="exact"))
            nominal = {n: p.default for n, p in scene.parameters.items()
                       if p.role == "uncontrollable"}
            configs = [config_from_json(c, f"configs[{i}]") for i, c in enumerate(row["configs"])]
            mg = margins(scene, load_task(task), configs, nominal)
            lines.append(
                f"| {env} | {task} | {m} | {row['n_configs']} | "
                f"{100 * row['success_rate']:.1f} % | "
                f"{100 * np.mean(row['success_original_code']):.1f} % | "
                f"{'yes' if mg['nominal'] else 'no'} | "
                f"{100 * mg['+x']:.1f} / {100 * mg['-x']:.1f} | "
                f"{100 * mg['+y']:.1f} / {100 * mg['-y']:.1f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if a.out:
        Path(a.out).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
