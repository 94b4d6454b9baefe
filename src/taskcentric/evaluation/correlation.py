"""Does the TOC score predict robustness? (dissertation Fig. 2.13)

Samples configurations that reach every goal of a task (uniformly: the base at
0.5-1.1 m from the goals' centre on either side with the goals 0.2-1.5 rad to
its left, the arm's side, everything else uniform within its bounds; kept when
every goal is reached, as the IK baseline's uniform sampler), scores each with TOC
(optimization model) and measures its Monte Carlo accuracy (exact models), and
reports the Pearson and Spearman correlations.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from taskcentric.fileio import atomic_output
from taskcentric.models.scene import Scene
from taskcentric.tasks.spec import TaskSpec
from taskcentric.toc.montecarlo import monte_carlo
from taskcentric.toc.scoring import TocScorer, combine, controllable_names


@dataclass(frozen=True)
class Correlation:
    scores: NDArray[np.float64]
    accuracy: NDArray[np.float64]
    success: NDArray[np.float64]
    pearson: float
    spearman: float
    sampled: int


def score_accuracy_correlation(
    task: TaskSpec,
    env: str = "bed",
    *,
    n: int = 50,
    trials: int = 100,
    seed: int = 0,
    max_samples: int = 40_000,
    person: str = "male_50th",
) -> Correlation:
    """``n`` full-reach configurations: TOC score vs Monte Carlo accuracy."""
    from scipy.stats import pearsonr, spearmanr

    opt = Scene(env, person)
    exact = Scene(env, person, variant="exact")
    scorer = TocScorer(opt, task)
    names = controllable_names(opt)
    lo = np.array([opt.parameters[k].bounds[0] for k in names])
    hi = np.array([opt.parameters[k].bounds[1] for k in names])
    opt.configure({})
    centre = opt.goals_world(task)[:, :3, 3].mean(axis=0)
    ix, iy, it = names.index("base_x"), names.index("base_y"), names.index("base_theta")
    rng = np.random.default_rng(seed)
    found, scores, sampled = [], [], 0
    while len(found) < n and sampled < max_samples:
        X = rng.uniform(lo, hi, (400, len(names)))
        r = rng.uniform(0.5, 1.1, 400)
        side = rng.choice([-1.0, 1.0], 400)
        a = side * rng.uniform(0.3, 0.7, 400) * np.pi
        X[:, ix] = np.clip(centre[0] + r * np.cos(a), lo[ix], hi[ix])
        X[:, iy] = np.clip(centre[1] + r * np.sin(a), lo[iy], hi[iy])
        bearing = np.arctan2(centre[1] - X[:, iy], centre[0] - X[:, ix])
        X[:, it] = bearing - rng.uniform(0.2, 1.5, 400)
        configs = [dict(zip(names, x.tolist())) for x in X]
        sampled += len(configs)
        for c, cs in zip(configs, scorer.score_configs(configs)):
            if cs.reached.all() and len(found) < n:
                found.append(c)
                scores.append(combine([cs], scorer.weights).score)
    acc, succ = [], []
    for i, c in enumerate(found):
        mc = monte_carlo(exact, task, [c], trials=trials, seed=seed + i)
        acc.append(mc.accuracy_mean)
        succ.append(mc.success_rate)
    s, a = np.array(scores), np.array(acc)
    ok = len(s) >= 3 and s.std() > 0 and a.std() > 0
    return Correlation(s, a, np.array(succ), float(pearsonr(s, a)[0]) if ok else float("nan"),
                       float(spearmanr(s, a)[0]) if ok else float("nan"), sampled)


def correlation_png(c: Correlation, out: str | Path, *, title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    ax.scatter(c.scores, 100 * c.accuracy, s=14)
    ax.set_xlabel("TOC score (reach + 0.1 x TC-manipulability)")
    ax.set_ylabel("Monte Carlo accuracy [%]")
    ax.set_title(title or f"Pearson r = {c.pearson:.2f}, Spearman = {c.spearman:.2f}")
    fig.tight_layout()
    out = Path(out)
    try:
        with atomic_output(out) as tmp:  # whole or not at all
            fig.savefig(tmp, format="png", dpi=110)
    finally:
        plt.close(fig)
    return out
