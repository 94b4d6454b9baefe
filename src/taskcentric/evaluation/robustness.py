"""Robustness maps (dissertation Fig. 2.10-2.12): goals reached as the person moves.

For chosen configurations, the fraction of a task's goals reached (exact test
models) over a grid of the person's position offsets, per configuration and
for the set combined (a goal counts if any configuration reaches it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import InvalidInputError
from taskcentric.fileio import atomic_output
from taskcentric.models.scene import Scene
from taskcentric.tasks.spec import TaskSpec
from taskcentric.toc.scoring import TocScorer


@dataclass(frozen=True)
class RobustnessMap:
    """``xs`` ``(nx,)``, ``ys`` ``(ny,)`` person offsets [m]; ``per_config``
    ``(k, ny, nx)`` and ``combined`` ``(ny, nx)`` fractions of goals reached."""

    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    per_config: NDArray[np.float64]
    combined: NDArray[np.float64]

    def full_reach_area(self) -> float:
        """Area [m^2] of the offsets from which the set reaches every goal."""
        cell = (self.xs[1] - self.xs[0]) * (self.ys[1] - self.ys[0]) if len(self.xs) > 1 else 0
        return float((self.combined >= 1.0 - 1e-9).sum() * cell)


def robustness_map(
    scene: Scene,
    task: TaskSpec,
    configs: Sequence[Mapping[str, float]],
    *,
    half_range: float = 0.35,
    step: float = 0.05,
) -> RobustnessMap:
    """Goals reached over person offsets ``[-half_range, half_range]^2`` at ``step``."""
    if not 0 < step <= half_range <= 1.0:
        raise InvalidInputError("robustness grid", (half_range, step),
                                "0 < step <= half_range <= 1 m")
    for name in ("person/offset_x", "person/offset_y"):
        if name not in scene.parameters:
            raise InvalidInputError("room parameter", name, "a room with person offsets")
    xs = np.arange(-half_range, half_range + 1e-9, step)
    ys = np.arange(-half_range, half_range + 1e-9, step)
    scorer = TocScorer(scene, task)
    batch = [{**c, "person/offset_x": float(x), "person/offset_y": float(y)}
             for y in ys for x in xs for c in configs]
    scores = scorer.score_configs(batch)
    k = len(configs)
    reached = np.array([s.reached for s in scores]).reshape(len(ys), len(xs), k, -1)
    w = scorer.weights
    per = np.moveaxis(reached.astype(float) @ w, 2, 0)
    combined = np.logical_or.reduce(reached, axis=2).astype(float) @ w
    return RobustnessMap(xs, ys, per, combined)


def robustness_map_png(rmap: RobustnessMap, out: str | Path, *, title: str = "") -> Path:
    """Panels per configuration and combined, % of goals reached over person offsets."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(f"config {i + 1}", p) for i, p in enumerate(rmap.per_config)]
    if len(panels) > 1:
        panels.append(("combined", rmap.combined))
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels) + 0.8, 3.6),
                             squeeze=False)
    ext = [rmap.xs[0], rmap.xs[-1], rmap.ys[0], rmap.ys[-1]]
    im = None
    for ax, (name, data) in zip(axes[0], panels):
        im = ax.imshow(100 * data, origin="lower", extent=ext, vmin=0, vmax=100, cmap="viridis")
        ax.set_title(name)
        ax.set_xlabel("person x offset [m]")
        ax.plot(0, 0, "r+", ms=10)
    axes[0][0].set_ylabel("person y offset [m]")
    fig.colorbar(im, ax=axes[0].tolist(), label="goals reached [%]", shrink=0.85)
    if title:
        fig.suptitle(title, y=1.04)
    out = Path(out)
    try:
        with atomic_output(out) as tmp:  # whole or not at all
            fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    return out
