"""Offscreen pictures of a scene: robot, person, furniture and goal poses as arrows.

Rendering uses MuJoCo's offscreen context: EGL by default (headless, no
display), OSMesa when ``MUJOCO_GL=osmesa`` is set before import.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from taskcentric.errors import InvalidInputError, TaskcentricError  # noqa: E402

GOAL_RGBA = np.array([0.1, 0.85, 0.2, 1.0], dtype=np.float32)
TOOL_RGBA = np.array([0.95, 0.8, 0.1, 1.0], dtype=np.float32)


@dataclass(frozen=True)
class View:
    """A free camera: ``lookat`` [m], ``distance`` [m], ``azimuth``/``elevation`` [deg]."""

    lookat: tuple[float, float, float] = (0.9, 0.0, 0.7)
    distance: float = 3.2
    azimuth: float = 225.0
    elevation: float = -35.0


def default_view(scene) -> View:
    """A three-quarter view of the person with the robot in frame."""
    head = scene.world_T_frame("head")[:3, 3]
    base = scene.world_T_base()[:3, 3]
    look = 0.5 * (head + base)
    look[2] = 0.75
    span = float(np.linalg.norm(head[:2] - base[:2]))
    return View(tuple(look), max(2.0, 1.3 + 1.3 * span), 215.0, -28.0)


def _add_arrow(
    scn: mujoco.MjvScene, start: NDArray, end: NDArray, width: float, rgba: NDArray
) -> None:
    if scn.ngeom >= scn.maxgeom:
        return
    g = scn.geoms[scn.ngeom]
    mujoco.mjv_initGeom(
        g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba
    )
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, width, start, end)
    scn.ngeom += 1


def _add_sphere(scn: mujoco.MjvScene, center: NDArray, radius: float, rgba: NDArray) -> None:
    if scn.ngeom >= scn.maxgeom:
        return
    mujoco.mjv_initGeom(
        scn.geoms[scn.ngeom],
        mujoco.mjtGeom.mjGEOM_SPHERE,
        np.array([radius, 0, 0]),
        np.asarray(center, dtype=float),
        np.eye(3).ravel(),
        rgba,
    )
    scn.ngeom += 1


def render_scene(
    scene,
    out: str | Path | None = None,
    *,
    goals_world: NDArray | None = None,
    width: int = 1200,
    height: int = 900,
    view: View | None = None,
    title: str | None = None,
) -> NDArray[np.uint8]:
    """Render the scene as configured; goals ``(n, 4, 4)`` are drawn as arrows along
    their approach (x) axis ending at the goal. Writes a PNG when ``out`` is given."""
    if not (16 <= width <= 4096 and 16 <= height <= 4096):
        raise InvalidInputError("image size", (width, height), "16..4096 pixels per side")
    model, data = scene.model, scene.data
    mujoco.mj_kinematics(model, data)
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as e:  # no GL context on this machine
        raise TaskcentricError(
            f"cannot open an offscreen OpenGL context ({type(e).__name__}: {e}); install "
            "EGL (apt-get install libegl1 libgl1-mesa-dri) or set MUJOCO_GL=osmesa with "
            "libosmesa6 and PyOpenGL installed"
        ) from None
    try:
        v = view or default_view(scene)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = v.lookat
        cam.distance = v.distance
        cam.azimuth = v.azimuth
        cam.elevation = v.elevation
        opt = mujoco.MjvOption()
        for g in range(6):
            opt.geomgroup[g] = 1 if g in (0, 1, 2) else 0
        opt.sitegroup[:] = 0
        renderer.update_scene(data, camera=cam, scene_option=opt)
        scn = renderer.scene
        if goals_world is not None:
            for T in np.asarray(goals_world).reshape(-1, 4, 4):
                tip = T[:3, 3]
                _add_arrow(scn, tip - 0.09 * T[:3, 0], tip, 0.008, GOAL_RGBA)
                _add_sphere(scn, tip, 0.009, GOAL_RGBA)
        img = renderer.render().copy()
    finally:
        renderer.close()
    if out is not None:
        save_png(img, out, title=title)
    return img


def save_png(img: NDArray[np.uint8], out: str | Path, *, title: str | None = None) -> Path:
    """Write an RGB image as PNG (with an optional title bar) at exactly ``out``.

    The file is written atomically (:func:`save_figure`); returns its path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    if not out.parent.is_dir():
        raise InvalidInputError("--out", str(out), "a path in an existing folder")
    h, w = img.shape[:2]
    fig = plt.figure(figsize=(w / 100, h / 100 + (0.4 if title else 0)), dpi=100)
    try:
        ax = fig.add_axes((0, 0, 1, h / (h + (40 if title else 0))))
        ax.imshow(img)
        ax.axis("off")
        if title:
            fig.text(0.5, 1 - 20 / (h + 40), title, ha="center", va="center", fontsize=14)
        return save_figure(fig, out, dpi=100)
    finally:
        plt.close(fig)


def save_figure(fig, out: str | Path, **savefig_kw) -> Path:
    """Save a matplotlib figure as PNG at exactly ``out`` (no extension is added).

    The image goes to a temporary file beside ``out`` and is renamed over it once
    complete (:func:`taskcentric.fileio.atomic_output`), so an unwritable folder or
    a full disk raises :class:`~taskcentric.errors.OutputError` and leaves no partial
    PNG behind.
    """
    from taskcentric.fileio import atomic_output

    out = Path(out)
    with atomic_output(out) as tmp:
        fig.savefig(tmp, format="png", **savefig_kw)
    return out
