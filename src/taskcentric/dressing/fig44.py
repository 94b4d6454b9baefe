"""Fig. 4.4 of the dissertation: pull outcomes over forearm angle x tool offset.

The sleeve is pulled along the forearm (the policy's forearm subtask: from
10 cm beyond the fingertip to 3 cm past the elbow) of the 50th-percentile
capsule arm, for forearm angles from the horizontal and tool offsets ``z``
above the forearm's axis (``y`` across it). The arm is straight and points
ahead (arm angles ``q = (90, 90 + angle, 0, 0)``, in the convention of
:mod:`taskcentric.dressing.arm`): with the elbow bent, the upper arm rises
behind the elbow into the tool's path at the pull's end (3 cm past the elbow,
10 cm above the forearm's axis), which is a property of the pose, not of the
policy's offset. The arm is simulated in isolation, as the original's PhysX
study was (Fig. 4.5, right), so the grid is not limited by the optimizer's
joint bounds (shoulder_y <= 100 deg).
"""

from __future__ import annotations

import csv
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from taskcentric.dressing.cloth import ClothParams, build_scene, simulate_pull
from taskcentric.dressing.garment import GownSpec
from taskcentric.dressing.policy import sleeve_trajectory

ANGLES_DEG: tuple[float, ...] = tuple(float(a) for a in range(-60, 61, 15))
Z_OFFSETS_M: tuple[float, ...] = tuple(round(0.02 * k, 2) for k in range(1, 14))
ELBOW_BEND_DEG = 0.0
PARTICIPANT = "male_50th"
SIDE = "right"
COLUMNS = ("angle_deg", "y_m", "z_m", "outcome", "reason", "dressed_fraction",
           "target_fraction", "peak_force_n", "tool_collision", "sim_seconds", "wall_seconds",
           "steps")


def fig44_pose(angle_deg: float) -> tuple[float, float, float, float]:
    """The arm angles [deg] that hold the forearm ``angle_deg`` above the horizontal."""
    return (90.0, 90.0 - ELBOW_BEND_DEG + float(angle_deg), 0.0, ELBOW_BEND_DEG)


@dataclass(frozen=True)
class Cell:
    """One simulation of the grid."""

    angle_deg: float
    y: float
    z: float


def run_cell(cell: Cell, params: ClothParams | None = None, gown: GownSpec | None = None,
             participant: str = PARTICIPANT) -> dict:
    """Simulate one cell; the CSV row as a dict."""
    from taskcentric.dressing.participant import load_participant

    person = load_participant(participant)
    arm = person.pose(SIDE, fig44_pose(cell.angle_deg))
    traj = sleeve_trajectory(arm, "forearm", (cell.y, cell.z))
    scene = build_scene(arm, traj, gown, params)
    r, _ = simulate_pull(scene, "forearm")
    return {"angle_deg": cell.angle_deg, "y_m": cell.y, "z_m": cell.z, "outcome": r.outcome,
            "reason": r.reason, "dressed_fraction": round(r.dressed_fraction, 4),
            "target_fraction": round(r.target_fraction, 4),
            "peak_force_n": round(r.peak_force, 4), "tool_collision": int(r.tool_collision),
            "sim_seconds": round(r.sim_seconds, 3), "wall_seconds": round(r.wall_seconds, 3),
            "steps": r.steps}


def _init_worker() -> None:  # one thread per process: the grid is the parallel part
    for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[v] = "1"


def run_grid(angles: Sequence[float] = ANGLES_DEG, z_offsets: Sequence[float] = Z_OFFSETS_M,
             y_offsets: Sequence[float] = (0.0,), workers: int = 1,
             progress: Callable[[int, int, dict], None] | None = None) -> list[dict]:
    """Every (angle, y, z) cell's row, in grid order."""
    cells = [Cell(float(a), float(y), float(z)) for a in angles for y in y_offsets
             for z in z_offsets]
    rows: list[dict] = []
    if workers <= 1:
        for k, c in enumerate(cells):
            rows.append(run_cell(c))
            if progress:
                progress(k + 1, len(cells), rows[-1])
        return rows
    with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker) as ex:
        for k, row in enumerate(ex.map(run_cell, cells)):
            rows.append(row)
            if progress:
                progress(k + 1, len(cells), row)
    return rows


def write_csv(rows: Sequence[dict], path: Path) -> None:
    from taskcentric.fileio import atomic_output

    with atomic_output(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS))
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in COLUMNS})


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in ("angle_deg", "y_m", "z_m", "dressed_fraction", "target_fraction",
                  "peak_force_n", "sim_seconds", "wall_seconds"):
            r[k] = float(r[k])
        r["tool_collision"] = int(r["tool_collision"])
        r["steps"] = int(r["steps"])
    return rows


def summary(rows: Sequence[dict]) -> dict:
    """Outcome counts, per-angle success centroids [m] and timing."""
    counts = {o: sum(r["outcome"] == o for r in rows) for o in ("success", "caught", "missed")}
    reasons: dict[str, int] = {}
    for r in rows:
        reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
    centroids = {}
    for a in sorted({r["angle_deg"] for r in rows}):
        zs = [r["z_m"] for r in rows if r["angle_deg"] == a and r["outcome"] == "success"]
        centroids[f"{a:g}"] = round(float(np.mean(zs)), 4) if zs else None
    simulated = [r for r in rows if r["steps"] > 0]
    sec = [r["wall_seconds"] for r in simulated]
    inner = [v for k, v in centroids.items() if v is not None and abs(float(k)) <= 30]
    return {"cells": len(rows), "counts": counts, "reasons": reasons,
            "success_centroid_z_m": centroids,
            "success_centroid_z_m_within_30deg": round(float(np.mean(inner)), 4) if inner
            else None,
            "simulated": len(simulated),
            "wall_seconds_median": round(float(np.median(sec)), 3) if sec else None,
            "wall_seconds_total": round(float(np.sum(sec)), 1) if sec else 0.0}


COLORS = {"success": "#2ca02c", "caught": "#f2c80f", "missed": "#d62728"}


def plot(rows: Sequence[dict], path: Path, title: str | None = None) -> None:
    """The figure: one square per cell, coloured by outcome (as Fig. 4.4, top)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from taskcentric.fileio import atomic_output

    rows0 = [r for r in rows if abs(r["y_m"]) < 1e-9] or list(rows)
    angles = sorted({r["angle_deg"] for r in rows0})
    zs = sorted({r["z_m"] for r in rows0})
    da = (angles[1] - angles[0]) if len(angles) > 1 else 15.0
    dz = (zs[1] - zs[0]) * 100 if len(zs) > 1 else 2.0
    fig, ax = plt.subplots(figsize=(7.0, 6.4), dpi=150)
    marks = {"tool_collision": ("x", 5, "caught: tool hits the arm"),
             "wrapped": (".", 4, "caught: sleeve bunched on the hand"),
             "stuck": ("^", 4, "caught: armhole stuck before the elbow"),
             "snagged": ("s", 3, "caught: snagged (force >= 2 N), then slipped off"),
             "force": ("D", 3, "caught: force stop (10 N)")}
    seen: list[str] = []
    for r in rows0:
        x, y = r["angle_deg"], r["z_m"] * 100
        ax.add_patch(plt.Rectangle((x - 0.46 * da, y - 0.46 * dz), 0.92 * da, 0.92 * dz,
                                   facecolor=COLORS[r["outcome"]], edgecolor="none"))
        if r["reason"] in marks:
            m, ms, _ = marks[r["reason"]]
            ax.plot(x, y, marker=m, color="black", ms=ms, mew=1.0, ls="none")
            if r["reason"] not in seen:
                seen.append(r["reason"])
    cx, cy = [], []
    for a in angles:
        s = [r["z_m"] * 100 for r in rows0 if r["angle_deg"] == a and r["outcome"] == "success"]
        if s:
            cx.append(a)
            cy.append(float(np.mean(s)))
    ax.plot(cx, cy, "o", mfc="none", mec="black", ms=9, mew=1.6, linestyle="none")
    ax.axhline(10.0, color="0.2", lw=1.0, ls="--")
    ax.set_xlim(angles[0] - 0.6 * da, angles[-1] + 0.6 * da)
    ax.set_ylim(zs[0] * 100 - 0.6 * dz, zs[-1] * 100 + 0.6 * dz)
    ax.set_xticks(angles)
    ticks = [z * 100 for z in zs]
    ax.set_yticks(ticks if len(ticks) <= 14 else ticks[::2])
    ax.set_xlabel("forearm angle from horizontal [deg] (positive: hand raised)")
    ax.set_ylabel("tool offset Z above the forearm's axis [cm]")
    n = len(rows0)
    ax.set_title(title or f"Sleeve pulled along the forearm, MuJoCo cloth ({n} simulations, "
                 "tool offset Y = 0)", fontsize=10)
    handles = [Patch(color=COLORS["success"], label="success (forearm in the sleeve)"),
               Patch(color=COLORS["caught"], label="caught on the arm"),
               Patch(color=COLORS["missed"], label="missed the opening"),
               *[Line2D([], [], marker=marks[k][0], color="black", ls="none",
                        ms=marks[k][1] + 1, label=marks[k][2])
                 for k in marks if k in seen],
               Line2D([], [], marker="o", mfc="none", mec="black", ls="none", ms=8,
                      label="centroid of successes"),
               Line2D([], [], color="0.2", ls="--", label="policy offset (10 cm)")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=2,
              fontsize=8, frameon=False)
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight")
    plt.close(fig)


def caption(rows: Sequence[dict]) -> str:
    s = summary(rows)
    c = s["counts"]
    return (f"Outcomes of {s['cells']} MuJoCo cloth simulations of the policy's forearm pull "
            f"(50th-percentile capsule arm, Y = 0): {c['success']} success, {c['caught']} "
            f"caught, {c['missed']} missed. Circles: centroid of the successful offsets per "
            f"angle (mean within +-30 deg: {s['success_centroid_z_m_within_30deg']} m).")


