"""Pictures of a sleeve pull: a strip of frames, as Fig. 4.4 (middle) of the dissertation."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from taskcentric.dressing.cloth import PullScene, set_state  # noqa: E402


def render_frames(scene: PullScene, frames: Sequence[NDArray[np.float64]], *,
                  width: int = 480, height: int = 360, azimuth: float = 120.0,
                  elevation: float = -15.0) -> list[NDArray[np.uint8]]:
    """RGB images (height, width, 3) of recorded frames, seen from the side of the arm."""
    from taskcentric.errors import TaskcentricError

    m = scene.model
    d = mujoco.MjData(m)
    arm = scene.arm
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = 0.5 * (arm.fingertip + arm.elbow) + np.array([0.0, 0.0, 0.03])
    cam.distance = 0.95
    cam.azimuth = azimuth
    cam.elevation = elevation
    opt = mujoco.MjvOption()
    try:
        renderer = mujoco.Renderer(m, height=height, width=width)
    except Exception as e:  # noqa: BLE001 - no GL context: say how to get one
        raise TaskcentricError(
            f"cannot render offscreen ({e}); set MUJOCO_GL=egl or osmesa") from None
    out = []
    try:
        for f in frames:
            set_state(scene, d, f)
            renderer.update_scene(d, camera=cam, scene_option=opt)
            out.append(renderer.render().copy())
    finally:
        renderer.close()
    return out


def save_strip(images: Sequence[NDArray[np.uint8]], times: Sequence[float], path: Path,
               title: str = "") -> None:
    """The images side by side, each labelled with its time [s], as one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from taskcentric.fileio import atomic_output

    n = len(images)
    fig, axes = plt.subplots(1, n, figsize=(2.6 * n, 2.4), dpi=150)
    for ax, img, t in zip(np.atleast_1d(axes), images, times, strict=True):
        ax.imshow(img)
        ax.set_axis_off()
        ax.set_title(f"t = {t:.1f} s", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
