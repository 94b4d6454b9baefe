"""Pictures of TOC results: the chosen configurations and score maps over the base pose.

* :func:`render_configs_png` draws each configuration of a set in the scene,
  side by side (like Fig. 2.7 of the dissertation).
* :func:`score_map` scores a grid of base positions, each at the best of
  ``thetas`` headings, and :func:`score_map_png` draws it as two heat maps,
  reach only and TOC (like Fig. 2.3), with the furniture outline, the goals
  and the chosen configurations.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import InvalidInputError
from taskcentric.models.render import View, render_scene, save_figure
from taskcentric.toc.result import config_from_json
from taskcentric.toc.scoring import TocScorer, combine

FloatArray = NDArray[np.float64]

FURNITURE_PREFIXES = ("bed/", "wheelchair/")
CAPTION_PX = 56  # caption band under each rendered panel [px]
MAX_BATCH = 4096  # configurations per score_configs call in score_map


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _as_config(c: Mapping[str, Any], i: int) -> dict[str, float]:
    """A configuration either as scene values or in the result.json format."""
    if "base" in c:
        return config_from_json(c, f"configs[{i}]")
    for k in ("base_x", "base_y", "base_theta", "torso"):
        if k not in c:
            raise InvalidInputError(
                f"configs[{i}]", dict(c), "scene values with base_x, base_y, base_theta, torso"
            )
    return {k: float(v) for k, v in c.items()}


def _check_out(out: str | Path) -> Path:
    p = Path(out)
    if not p.parent.is_dir():
        raise InvalidInputError("out", str(p), "a path in an existing directory")
    return p


def describe_config(c: Mapping[str, float]) -> str:
    """One line: base [m, deg], torso [m] and bed height [m] / head rest [deg] if any."""
    theta = round(math.degrees(c["base_theta"])) % 360  # so -0.1 deg reads 0, not 360
    s = f"x {c['base_x']:.2f} y {c['base_y']:.2f} \u03b8 {theta:.0f}\u00b0 torso {c['torso']:.2f} m"
    if "bed/height" in c or "bed/head_rest" in c:
        s += (
            f", bed {c.get('bed/height', 0.0):.2f} m / "
            f"{math.degrees(c.get('bed/head_rest', 0.0)):.0f}\u00b0"
        )
    return s


def config_view(scene, goals_world: FloatArray) -> View:
    """A three-quarter view of the configured scene framing the robot and the goals.

    Looks at the midpoint of the base and the goals' centroid, from the side of
    the base-goal line, a little behind the robot, so neither hides the other.
    """
    base = scene.world_T_base()[:3, 3]
    goals = np.asarray(goals_world).reshape(-1, 4, 4)[:, :3, 3]
    centre = goals.mean(axis=0)
    d = centre[:2] - base[:2]
    span = float(np.linalg.norm(d))
    heading = math.degrees(math.atan2(d[1], d[0])) if span > 1e-6 else 0.0
    look = 0.5 * (base + centre)
    look[2] = 0.5 * (0.75 + centre[2])
    distance = max(2.2, 1.6 + 1.2 * span)
    elevation = -35.0
    head = scene.world_T_frame("head")[:3, 3]

    def camera_xy(azimuth: float) -> FloatArray:
        a, e = math.radians(azimuth), math.radians(elevation)
        return look[:2] - distance * math.cos(e) * np.array([math.cos(a), math.sin(a)])

    # Across the base->goals line (robot at one side of the picture, goals at the
    # other), from the side away from the person's head so the body does not hide it.
    az = max(
        (heading + 75.0, heading - 75.0),
        key=lambda a: float(np.linalg.norm(camera_xy(a) - head[:2])),
    )
    return View(tuple(float(v) for v in look), distance, az, elevation)


def render_configs_png(
    scene,
    task,
    configs: Sequence[Mapping[str, Any]],
    out: str | Path,
    *,
    width: int = 640,
    height: int = 480,
    titles: Sequence[str] | None = None,
    reached: Sequence[Sequence[bool]] | None = None,
) -> Path:
    """Render each configuration in ``scene`` (pass the exact variant), side by side.

    Args:
        scene: the scene; it is left configured with the last configuration.
        task: the task whose goals are drawn as arrows.
        configs: scene values (``base_x``... ``bed/head_rest``) or result.json entries.
        out: the PNG to write.
        width, height: size of one rendered panel [px]; a caption band of
            ``CAPTION_PX`` is added under it.
        titles: one caption per configuration (default: its values).
        reached: per configuration, which goals ``(n_goals,)`` it reaches (added
            to the caption).

    Returns:
        The path written; the image is ``len(configs) * width`` by
        ``height + CAPTION_PX`` pixels.
    """
    out = _check_out(out)
    cs = [_as_config(c, i) for i, c in enumerate(configs)]
    if not cs:
        raise InvalidInputError("configs", list(configs), "at least one configuration")
    for name, seq in (("titles", titles), ("reached", reached)):
        if seq is not None and len(seq) != len(cs):
            raise InvalidInputError(name, list(seq), f"one entry per configuration ({len(cs)})")
    images, captions = [], []
    from taskcentric.reach import ReachEvaluator

    evaluator = ReachEvaluator(scene, task.arm)
    for i, c in enumerate(cs):
        scene.configure(c, arm=task.arm)
        goals = scene.goals_world(task)
        # show the arm at the best solution of the first goal it reaches (as Fig. 2.7)
        res = evaluator.evaluate_world(goals)
        if res.reached.any():
            k = int(np.flatnonzero(res.reached)[0])
            scene.data.qpos[scene.arm_qpos_adr[task.arm]] = res.q[k]
        images.append(
            render_scene(
                scene, goals_world=goals, width=width, height=height, view=config_view(scene, goals)
            )
        )
        cap = titles[i] if titles is not None else f"config {i + 1}: {describe_config(c)}"
        if reached is not None:
            r = np.asarray(reached[i], dtype=bool)
            hit = [str(k + 1) for k in np.flatnonzero(r)]
            cap += (
                f"\nreaches goals {', '.join(hit)} of {r.size}"
                if hit
                else f"\nreaches none of {r.size} goals"
            )
        captions.append(cap)

    plt = _pyplot()
    dpi = 100
    n = len(cs)
    total_h = height + CAPTION_PX
    fig = plt.figure(figsize=(n * width / dpi, total_h / dpi), dpi=dpi)
    for i, (img, cap) in enumerate(zip(images, captions)):
        ax = fig.add_axes((i / n, CAPTION_PX / total_h, 1 / n, height / total_h))
        ax.imshow(img)
        ax.axis("off")
        fig.text(
            (i + 0.5) / n,
            0.5 * CAPTION_PX / total_h,
            cap,
            ha="center",
            va="center",
            fontsize=max(7.0, min(11.0, width / 58)),
        )
    save_figure(fig, out, dpi=dpi)  # atomic: no partial PNG on a full disk
    plt.close(fig)
    return out


# ---------------------------------------------------------------------- score map
@dataclass(frozen=True)
class ScoreMap:
    """Best scores over the base heading on a grid of base positions.

    ``xs`` ``(nx,)`` and ``ys`` ``(ny,)`` [m] are the cell centres; ``toc`` and
    ``reach`` ``(ny, nx)`` the best TOC score (the negative heuristic where
    nothing is reached) and the best weighted fraction of goals reached (0
    where none); ``best_theta`` ``(ny, nx)`` [rad] the heading of the best TOC
    score; ``thetas`` the headings tried [rad]; ``template`` the rest of the
    configuration (torso, furniture).
    """

    xs: FloatArray
    ys: FloatArray
    toc: FloatArray
    reach: FloatArray
    best_theta: FloatArray
    thetas: FloatArray
    template: Mapping[str, float] = field(default_factory=dict)

    @property
    def reached_any(self) -> NDArray[np.bool_]:
        """Cells where some goal is reached, ``(ny, nx)``."""
        return self.reach > 0


def _axis(r: tuple[float, float], step: float, name: str) -> FloatArray:
    lo, hi = float(r[0]), float(r[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise InvalidInputError(name, r, "(low, high) [m] with low <= high")
    n = int(math.floor((hi - lo) / step + 1e-9)) + 1
    return lo + step * np.arange(n)


def score_map(
    scorer: TocScorer,
    template_config: Mapping[str, Any],
    *,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    step: float = 0.05,
    thetas: int = 16,
) -> ScoreMap:
    """Score base positions on a grid, each at the best of ``thetas`` headings.

    Args:
        scorer: scores configurations (its scene, task and uncontrollable values).
        template_config: the rest of the configuration (torso, furniture), scene
            values or a result.json entry; its base pose is replaced per cell.
        x_range, y_range: grid bounds [m], both ends included when on the grid.
        step: grid spacing [m].
        thetas: headings per cell, evenly spaced over [0, 2 pi) [rad].

    The TOC score of one configuration is that of a set of one (Eq. 2.10); the
    reach score is ``sum_k w_k W(r, x_k)`` (Eq. 2.3). Rows are scored in
    batches of up to ``MAX_BATCH`` configurations (whole rows, all headings).
    """
    if not (step > 0 and math.isfinite(step)):
        raise InvalidInputError("step", step, "a grid spacing > 0 [m]")
    if int(thetas) != thetas or thetas < 1:
        raise InvalidInputError("thetas", thetas, "a number of headings >= 1")
    template = _as_config(template_config, 0)
    xs = _axis(x_range, step, "x_range")
    ys = _axis(y_range, step, "y_range")
    th = 2.0 * np.pi * np.arange(int(thetas)) / int(thetas)
    nx, ny, nt = xs.size, ys.size, th.size
    w = scorer.weights
    toc = np.empty((ny, nx, nt))
    reach = np.empty((ny, nx, nt))
    rows_per_batch = max(1, MAX_BATCH // (nx * nt))
    for r0 in range(0, ny, rows_per_batch):
        rows = range(r0, min(ny, r0 + rows_per_batch))
        batch = [
            {**template, "base_x": float(x), "base_y": float(ys[j]), "base_theta": float(t)}
            for j in rows
            for x in xs
            for t in th
        ]
        scores = scorer.score_configs(batch)
        toc_b = np.array([combine([cs], w).score for cs in scores])
        reach_b = np.array([float(cs.reached @ w) for cs in scores])
        toc[r0 : rows.stop] = toc_b.reshape(len(rows), nx, nt)
        reach[r0 : rows.stop] = reach_b.reshape(len(rows), nx, nt)
    best = np.argmax(toc, axis=2)
    return ScoreMap(xs, ys, toc.max(axis=2), reach.max(axis=2), th[best], th, dict(template))


def _hull(points: FloatArray) -> FloatArray:
    """Convex hull of 2-D points ``(n, 2)``, counter-clockwise (monotone chain)."""
    pts = sorted(set(map(tuple, np.round(points, 6))))
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        h: list[tuple[float, float]] = []
        for p in seq:
            while (
                len(h) >= 2
                and (
                    (h[-1][0] - h[-2][0]) * (p[1] - h[-2][1])
                    - (h[-1][1] - h[-2][1]) * (p[0] - h[-2][0])
                )
                <= 0
            ):
                h.pop()
            h.append(p)
        return h

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def furniture_footprints(scene) -> list[FloatArray]:
    """World x-y outlines ``(k, 2)`` [m] of the scene's bed or wheelchair geoms as configured."""
    import mujoco

    m, d = scene.model, scene.data
    out = []
    u = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
    for g in range(m.ngeom):
        if not m.geom(g).name.startswith(FURNITURE_PREFIXES):
            continue
        size, kind = m.geom_size[g], m.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            local = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * size
        elif kind in (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE):
            ring = np.stack([size[0] * np.cos(u), size[0] * np.sin(u)], axis=1)
            half = size[1] + (size[0] if kind == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0)
            local = np.concatenate([np.c_[ring, np.full(u.size, z)] for z in (-half, half)])
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            local = np.c_[size[0] * np.cos(u), size[0] * np.sin(u), np.zeros(u.size)]
        else:  # meshes, ellipsoids...: the bounding sphere's circle
            r = m.geom_rbound[g]
            local = np.c_[r * np.cos(u), r * np.sin(u), np.zeros(u.size)]
        world = local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
        out.append(_hull(world[:, :2]))
    return out


def score_map_png(
    smap: ScoreMap,
    scene,
    task,
    out: str | Path,
    *,
    configs: Sequence[Mapping[str, Any]] | None = None,
) -> Path:
    """Draw a score map as two heat maps over the base position (Fig. 2.3).

    Left the reach-only score, right the TOC score, each the best over the
    headings; cells where no goal is reached are grey. Both show the furniture
    outline and the goals (``scene`` configured with the map's template; pass
    the exact variant) and, if given, the chosen configurations as arrows at
    the base position along the heading.
    """
    from matplotlib import patheffects
    from matplotlib.colors import Normalize, TwoSlopeNorm

    out = _check_out(out)
    cs = [_as_config(c, i) for i, c in enumerate(configs or ())]
    scene.configure({k: v for k, v in smap.template.items() if k in scene.parameters}, arm=task.arm)
    goals = scene.goals_world(task)[:, :2, 3]
    outlines = furniture_footprints(scene)

    plt = _pyplot()
    dx = float(smap.xs[1] - smap.xs[0]) if smap.xs.size > 1 else 0.05
    dy = float(smap.ys[1] - smap.ys[0]) if smap.ys.size > 1 else dx
    extent = (smap.xs[0] - dx / 2, smap.xs[-1] + dx / 2, smap.ys[0] - dy / 2, smap.ys[-1] + dy / 2)
    pts = [np.array([[extent[0], extent[2]], [extent[1], extent[3]]]), goals, *outlines]
    if cs:
        pts.append(np.array([[c["base_x"], c["base_y"]] for c in cs]))
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0) - 0.1, allp.max(axis=0) + 0.1
    aspect = (hi[1] - lo[1]) / (hi[0] - lo[0])
    panel_w = 3.6
    fig, axes = plt.subplots(
        1,
        2,
        figsize=(2 * panel_w + 1.6, (panel_w - 0.4) * aspect + 1.1),
        dpi=150,
        layout="constrained",
    )
    mask = ~smap.reached_any
    toc_hi = float(smap.toc.max())
    if toc_hi > 1.0 + 1e-6:  # half the colours for the spread above 1 that TOC adds
        toc_norm: Normalize = TwoSlopeNorm(1.0, 0.0, toc_hi)
        toc_ticks = [0.0, 0.25, 0.5, 0.75, 1.0, 1.0 + (toc_hi - 1.0) / 2, toc_hi]
    else:
        toc_norm, toc_ticks = Normalize(0.0, 1.0), [0.0, 0.25, 0.5, 0.75, 1.0]
    panels = (
        (
            "reach only",
            smap.reach,
            "fraction of goals reached (weighted)",
            Normalize(0.0, 1.0),
            [0.0, 0.25, 0.5, 0.75, 1.0],
        ),
        (
            "TOC score",
            smap.toc,
            "TOC score (reach + \u03b2 \u00b7 TC-manipulability)",
            toc_norm,
            toc_ticks,
        ),
    )
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.82")
    for ax, (name, values, label, norm, ticks) in zip(axes, panels):
        im = ax.imshow(
            np.ma.masked_array(values, mask),
            origin="lower",
            extent=extent,
            cmap=cmap,
            norm=norm,
            interpolation="nearest",
        )
        for poly in outlines:
            ax.fill(poly[:, 0], poly[:, 1], facecolor="none", edgecolor="k", lw=0.8)
        ax.scatter(
            goals[:, 0],
            goals[:, 1],
            s=18,
            c="red",
            edgecolors="white",
            linewidths=0.6,
            zorder=4,
            label="goals",
        )
        for i, c in enumerate(cs):
            x, y, t = c["base_x"], c["base_y"], c["base_theta"]
            ax.annotate(
                "",
                xy=(x + 0.25 * math.cos(t), y + 0.25 * math.sin(t)),
                xytext=(x, y),
                arrowprops={"arrowstyle": "-|>", "color": "magenta", "lw": 1.8},
                zorder=5,
            )
            ax.plot([x], [y], "o", ms=4, color="magenta", mec="white", mew=0.6, zorder=5)
            ax.text(
                x - 0.12 * math.cos(t),
                y - 0.12 * math.sin(t),
                str(i + 1),
                color="magenta",
                fontsize=8,
                fontweight="bold",
                ha="center",
                va="center",
                zorder=5,
                path_effects=[patheffects.withStroke(linewidth=2, foreground="w")],
            )
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("base x [m]", fontsize=8)
        ax.set_ylabel("base y [m]", fontsize=8)
        ax.tick_params(labelsize=7)
        cb = fig.colorbar(im, ax=ax, shrink=0.9, pad=0.02, ticks=ticks, format="%.3g")
        cb.set_label(label, fontsize=7)
        cb.ax.tick_params(labelsize=7)
    nt = smap.thetas.size
    rest = describe_config({**smap.template, "base_x": 0.0, "base_y": 0.0, "base_theta": 0.0})
    fig.suptitle(
        f"{task.name}: best over {nt} headings ({360 / nt:.1f}\u00b0 apart), grey: no goal "
        f"reached\n{rest[rest.index('torso') :]}",
        fontsize=9,
    )
    save_figure(fig, out, dpi=150)
    plt.close(fig)
    return out
