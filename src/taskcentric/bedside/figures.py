"""Pictures of the pressure mat: an image with the true and estimated heads (Fig. 3.5)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from taskcentric.bedside import devices
from taskcentric.bedside.estimation import HEAD_FROM_TOP_M, HeadEstimate
from taskcentric.bedside.pressure import KPA_PER_MMHG, geometry_of
from taskcentric.fileio import atomic_output

_COLOURS = ("#ff3b30", "#00c7ff", "#ffd60a", "#bf5af2")


def plot_pressure_image(
    image: devices.PressureImage,
    path: str | Path,
    *,
    true_head: Sequence[float] | None = None,
    estimates: Sequence[HeadEstimate] = (),
    title: str | None = None,
    assumed_row_m: float | None = HEAD_FROM_TOP_M,
) -> Path:
    """Write a PNG of ``image``: the pressure map as seen from above (head end at the top,
    the supine person's left, bed ``+y``, to the right), in mat coordinates [cm], with
    the true head (``true_head``: bed-frame ``(x, y, ...)`` [m] of the head centre) and
    every estimate (a star in a circle, as in Fig. 3.5), labelled with its estimator
    and its lateral error. ``assumed_row_m`` draws the dissertation's assumed head row
    (None: not drawn). Returns the path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = geometry_of(image)
    p = np.asarray(image.taxels, dtype=float)
    u_edges = np.array([0.0, g.length]) * 100
    v_edges = np.array([-g.width / 2, g.width / 2]) * 100
    fig, ax = plt.subplots(figsize=(4.8, 8.2), dpi=110)
    shown = np.where(p > 0, p, np.nan)
    im = ax.imshow(shown, cmap="viridis", origin="upper", interpolation="nearest",
                   extent=(v_edges[0], v_edges[1], u_edges[1], u_edges[0]),
                   vmin=0.0, vmax=max(float(np.nanmax(p)) if p.any() else 1.0, 1e-6))
    ax.set_facecolor("#101018")
    cb = fig.colorbar(im, ax=ax, fraction=0.05, pad=0.03)
    cb.set_label(f"pressure [kPa]  (1 kPa = {1 / KPA_PER_MMHG:.1f} mmHg)")
    if assumed_row_m is not None:
        ax.axhline(assumed_row_m * 100, color="white", lw=0.8, ls="--", alpha=0.7)
        ax.text(v_edges[0] + 1, assumed_row_m * 100 - 1.2,
                f"assumed head row ({assumed_row_m * 100:.0f} cm)", color="white",
                fontsize=7, alpha=0.9)
    handles = []
    if true_head is not None:
        tu, tv, _ = g.bed_to_uv(np.asarray(true_head[:3] if len(true_head) >= 3
                                           else [*true_head[:2], g.surface_z], dtype=float))
        handles.append(ax.plot(tv * 100, tu * 100, marker="+", ms=22, mew=1.8, color="#ff2d95",
                               ls="none", zorder=5, label="true head centre")[0])
    for k, est in enumerate(estimates):
        c = _COLOURS[k % len(_COLOURS)]
        label = est.estimator or f"estimate {k + 1}"
        if true_head is not None:
            label += f" (|dy| {abs(est.y - true_head[1]) * 100:.1f} cm)"
        ax.plot(est.v * 100, est.u * 100, marker="o", ms=17, mfc="none", mec=c, mew=1.6,
                ls="none", zorder=4)
        handles.append(ax.plot(est.v * 100, est.u * 100, marker="*", ms=10, color=c,
                               mec="black", mew=0.4, ls="none", zorder=4, label=label)[0])
    ax.set_xlabel("across the bed (Y) [cm]: + = the person's left")
    ax.set_ylabel("along the bed (X), from the mat's top edge [cm]")
    load = float(p.sum()) * 1e3 * g.pitch**2 / 9.81
    ax.set_title(title or f"pressure image, t = {image.time:.1f} s, load {load:.1f} kg",
                 fontsize=9)
    if handles:
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.07),
                  fontsize=7.5, frameon=False, ncol=1)
    fig.tight_layout()
    path = Path(path)
    try:
        with atomic_output(path) as tmp:  # whole or not at all: never a truncated PNG
            fig.savefig(tmp, format="png")
    finally:
        plt.close(fig)
    return path
