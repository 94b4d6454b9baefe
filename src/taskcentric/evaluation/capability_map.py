"""Capability map: an offline table of how well one arm reaches each point near its shoulder.

The capability (or reachability) map of Zacharias et al. ([26] of the
dissertation), as OpenRAVE's ``kinematicreachability`` module builds it for the
capability-map baselines of Section 2.4.2 (original_system.md §6): space around
the arm is cut into voxels, and a voxel's score is the fraction of a fixed
sample of tool orientations, placed at the voxel centre, for which the arm has
at least one in-limit IK solution. The environment is ignored, and a lookup is
translation-only (the goal's orientation is not used), as in the original.

The map is built once per arm, IK solver and resolution and cached on disk
(:func:`cached`); a cached file records what it was built from and is refused
when the robot description or the solver differ.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from taskcentric import __version__
from taskcentric.errors import InvalidInputError, ModelFileError
from taskcentric.kinematics.base import IKSolver
from taskcentric.models.robot import ArmKinematics

FloatArray = NDArray[np.float64]

FORMAT_VERSION = 1
MAX_MAP_BYTES = 1024 * 1024 * 1024  # a map file read back is at most 1 GB
# Goals (voxels x orientations) handed to the IK solver per call.
_GOALS_PER_CALL = 131_072
# Attributes that fix what an IK backend answers, by backend (the sweep step first).
_SOLVER_STEP_ATTRS = ("pan_step", "roll_step", "step")


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/taskcentric``, or ``~/.cache/taskcentric`` when it is unset."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "taskcentric"


def shoulder_origin(kin: ArmKinematics, torso: float) -> FloatArray:
    """Shoulder-pan joint origin ``(3,)`` [m] in ``base_link`` at torso height ``torso`` [m]."""
    robot = kin.robot
    return (
        np.array(robot.torso.origin)
        + torso * np.array(robot.torso.axis)
        + np.array(kin.arm.joints[0].origin)
    )


def arm_reach(kin: ArmKinematics) -> float:
    """Upper bound [m] on the tool's distance from the shoulder-pan origin.

    The sum of the link offsets after the pan joint plus the tool offset
    (1.001 m for the PR2).
    """
    links = sum(float(np.linalg.norm(j.origin)) for j in kin.arm.joints[1:])
    return links + float(np.linalg.norm(kin.arm.tool_offset))


def _solver_step(solver: IKSolver) -> float:
    for name in _SOLVER_STEP_ATTRS:
        value = getattr(solver, name, None)
        if value is not None:
            return float(value)
    return float("nan")


def _solver_name(solver: IKSolver) -> str:
    name = type(solver).__name__
    sweep = getattr(solver, "sweep", None)
    if sweep is not None:
        name += f"[{sweep}]"
    if getattr(solver, "refine_values", None) is not None:
        name += "+refine"
    return name


def _solver_limits(solver: IKSolver) -> list[list[float]]:
    limits = getattr(solver, "limits", None)
    if limits is None:
        return []
    return [
        [float(x) for x in np.asarray(limits.lower)],
        [float(x) for x in np.asarray(limits.upper)],
    ]


def kinematics_hash(kin: ArmKinematics) -> str:
    """sha256 (16 hex digits) of everything in the robot file that moves this arm's tool."""
    robot = kin.robot
    desc = {
        "torso": [robot.torso.origin, robot.torso.axis],
        "arm": kin.side,
        "joints": [[j.name, j.origin, j.axis, j.hard, j.soft] for j in kin.arm.joints],
        "tool_offset": kin.arm.tool_offset,
    }
    text = json.dumps(desc, sort_keys=True, default=list)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _model_hash(kin: ArmKinematics, solver: IKSolver) -> str:
    """Hash of the arm's kinematics and the solver (kind, step, limits)."""
    desc = [
        kinematics_hash(kin),
        _solver_name(solver),
        repr(_solver_step(solver)),
        _solver_limits(solver),
    ]
    return hashlib.sha256(json.dumps(desc).encode()).hexdigest()[:16]


def sample_orientations(n: int, seed: int) -> FloatArray:
    """``(n, 3, 3)`` rotation matrices, a seeded uniform random sample of SO(3)."""
    if n < 1:
        raise InvalidInputError("n_orientations", n, "a positive integer")
    return Rotation.random(n, random_state=seed).as_matrix()


@dataclass(frozen=True)
class CapabilityMap:
    """Per-voxel reachability of one arm, in ``base_link`` at torso height ``torso``.

    Voxel ``(i, j, k)`` has its centre at ``origin + resolution * (i, j, k)``;
    the grid is a cube centred on the shoulder-pan origin.

    Attributes:
        grid: ``(nx, ny, nz)`` fraction of orientations with an IK solution, in [0, 1].
        origin: ``(3,)`` centre of voxel ``(0, 0, 0)`` [m] in ``base_link``.
        resolution: voxel edge [m].
        n_orientations: orientations sampled per voxel.
        torso: torso height the map was built at [m].
        torso_axis: ``(3,)`` unit direction the torso moves the arm in ``base_link``.
        radius: voxels whose centre is farther than this from the shoulder-pan origin
            score 0 [m].
        seed: seed of the orientation sample.
        arm: ``"left"`` or ``"right"``.
        robot: robot name.
        solver: IK backend class (and variant) the map was built with.
        solver_step: the backend's sweep step [rad].
        kinematics_hash: :func:`kinematics_hash` of the arm at build time.
        model_hash: hash of the kinematics and the solver together.
        version: taskcentric version that built the map.
    """

    grid: FloatArray
    origin: FloatArray
    resolution: float
    n_orientations: int
    torso: float
    torso_axis: FloatArray
    radius: float
    seed: int
    arm: str
    robot: str
    solver: str
    solver_step: float
    kinematics_hash: str
    model_hash: str
    version: str = __version__

    # ------------------------------------------------------------------ build

    @classmethod
    def build(
        cls,
        kin: ArmKinematics,
        solver: IKSolver,
        *,
        resolution: float = 0.05,
        n_orientations: int = 64,
        torso: float = 0.0,
        radius: float | None = None,
        seed: int = 0,
        progress: Callable[[int, int], None] | None = None,
    ) -> CapabilityMap:
        """Score every voxel within ``radius`` [m] of the shoulder-pan origin.

        Args:
            kin: the arm's kinematics (``ArmKinematics``).
            solver: its IK backend; ``solver.solve`` is called with all orientations
                of a few thousand voxels at a time.
            resolution: voxel edge [m].
            n_orientations: size of the orientation sample, the same for every voxel.
            torso: torso height [m] to build at.
            radius: half the cube's side [m]; default the arm's reach plus 5 cm.
            seed: seed of the orientation sample.
            progress: called as ``progress(done_voxels, total_voxels)``.
        """
        if not resolution > 0:
            raise InvalidInputError("resolution", resolution, "> 0 [m]")
        if radius is None:
            radius = arm_reach(kin) + 0.05
        if not radius > 0:
            raise InvalidInputError("radius", radius, "> 0 [m]")
        if getattr(solver, "arm", kin.side) != kin.side:
            raise InvalidInputError("solver arm", solver.arm, f"'{kin.side}' (the arm of kin)")
        rotations = sample_orientations(n_orientations, seed)

        center = shoulder_origin(kin, torso)
        half = int(np.ceil(radius / resolution - 1e-9))
        n_side = 2 * half + 1
        origin = center - half * resolution
        idx = np.indices((n_side,) * 3).reshape(3, -1).T
        centres = origin + resolution * idx
        inside = np.flatnonzero(np.linalg.norm(centres - center, axis=1) <= radius + 1e-9)

        counts = np.zeros(centres.shape[0])
        per_call = max(1, _GOALS_PER_CALL // n_orientations)
        total = int(inside.size)
        if progress is not None:
            progress(0, total)
        goals = np.zeros((per_call, n_orientations, 4, 4))
        goals[:, :, :3, :3] = rotations
        goals[:, :, 3, 3] = 1.0
        for start in range(0, total, per_call):
            chunk = inside[start : start + per_call]
            m = chunk.size
            goals[:m, :, :3, 3] = centres[chunk, None, :]
            result = solver.solve(goals[:m].reshape(-1, 4, 4), torso)
            solved = np.unique(result.goal_index)  # each (voxel, orientation) once
            counts[chunk] = np.bincount(solved // n_orientations, minlength=m)[:m]
            if progress is not None:
                progress(start + m, total)

        return cls(
            grid=(counts / n_orientations).reshape((n_side,) * 3),
            origin=origin,
            resolution=float(resolution),
            n_orientations=int(n_orientations),
            torso=float(torso),
            torso_axis=np.array(kin.robot.torso.axis, dtype=float),
            radius=float(radius),
            seed=int(seed),
            arm=kin.side,
            robot=kin.robot.name,
            solver=_solver_name(solver),
            solver_step=_solver_step(solver),
            kinematics_hash=kinematics_hash(kin),
            model_hash=_model_hash(kin, solver),
        )

    # ------------------------------------------------------------------ query

    def score(self, points_base: ArrayLike, torso: float | ArrayLike) -> FloatArray:
        """Score ``(n,)`` of the voxel nearest each point ``(n, 3)`` [m] in ``base_link``.

        ``torso`` [m] (scalar or ``(n,)``) is the torso height the points are to be
        reached at. The arm rides rigidly on the torso, so a point at torso ``t``
        is looked up shifted by ``-(t - self.torso)`` along the torso axis. For the
        PR2 this is exact: the torso is a vertical prismatic joint carrying both
        arms, so the whole arm chain translates with it unchanged. Points outside
        the grid score 0; orientation is ignored, as in the original.
        """
        p = np.asarray(points_base, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3:
            raise InvalidInputError("points_base shape", p.shape, "(n, 3)")
        t = np.broadcast_to(np.asarray(torso, dtype=float), (p.shape[0],))
        local = p - (t - self.torso)[:, None] * self.torso_axis
        ijk = np.rint((local - self.origin) / self.resolution).astype(np.int64)
        shape = np.array(self.grid.shape)
        inside = np.all((ijk >= 0) & (ijk < shape), axis=1)
        out = np.zeros(p.shape[0])
        i, j, k = ijk[inside].T
        out[inside] = self.grid[i, j, k]
        return out

    def voxel_centres(self) -> FloatArray:
        """``(nx, ny, nz, 3)`` voxel centres [m] in ``base_link`` at ``self.torso``."""
        idx = np.indices(self.grid.shape).transpose(1, 2, 3, 0)
        return self.origin + self.resolution * idx

    # ------------------------------------------------------------------ files

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write an ``.npz`` (no pickled objects), atomically; returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fields = {
            "format_version": np.int64(FORMAT_VERSION),
            "grid": self.grid,
            "origin": self.origin,
            "resolution": np.float64(self.resolution),
            "n_orientations": np.int64(self.n_orientations),
            "torso": np.float64(self.torso),
            "torso_axis": self.torso_axis,
            "radius": np.float64(self.radius),
            "seed": np.int64(self.seed),
            "arm": np.str_(self.arm),
            "robot": np.str_(self.robot),
            "solver": np.str_(self.solver),
            "solver_step": np.float64(self.solver_step),
            "kinematics_hash": np.str_(self.kinematics_hash),
            "model_hash": np.str_(self.model_hash),
            "version": np.str_(self.version),
        }
        # a temporary file in the same folder, flushed, then a rename: readers never see
        # half a map; a full disk is an OutputError naming the path
        from taskcentric.fileio import atomic_output

        with atomic_output(path) as tmp, open(tmp, "wb") as f:
            np.savez_compressed(f, **fields)
        return path

    @classmethod
    def load(
        cls,
        path: str | os.PathLike[str],
        kin: ArmKinematics | None = None,
        solver: IKSolver | None = None,
    ) -> CapabilityMap:
        """Read a map written by :meth:`save`.

        With ``kin`` (and ``solver``) given, a map built for another arm, robot,
        kinematic description or solver (kind or step) raises ``ModelFileError``
        naming the file and the field that differs.
        """
        from taskcentric.fileio import open_regular

        p = str(path)
        try:  # a regular file only (a FIFO would hang np.load), of a sane size
            with open_regular(p, kind="capability map file", max_bytes=MAX_MAP_BYTES) as f, \
                    np.load(f, allow_pickle=False) as z:
                d = {k: z[k] for k in z.files}
        except (OSError, ValueError) as e:
            raise ModelFileError(p, f"not a readable .npz capability map: {e}") from None
        missing = sorted(set(_FIELDS) - set(d))
        if missing:
            raise ModelFileError(p, f"not a capability map: missing field(s) {', '.join(missing)}")
        if int(d["format_version"]) != FORMAT_VERSION:
            raise ModelFileError(
                p, f"format_version {int(d['format_version'])}; this code reads {FORMAT_VERSION}"
            )
        cmap = cls(
            grid=np.asarray(d["grid"], dtype=float),
            origin=np.asarray(d["origin"], dtype=float),
            resolution=float(d["resolution"]),
            n_orientations=int(d["n_orientations"]),
            torso=float(d["torso"]),
            torso_axis=np.asarray(d["torso_axis"], dtype=float),
            radius=float(d["radius"]),
            seed=int(d["seed"]),
            arm=str(d["arm"]),
            robot=str(d["robot"]),
            solver=str(d["solver"]),
            solver_step=float(d["solver_step"]),
            kinematics_hash=str(d["kinematics_hash"]),
            model_hash=str(d["model_hash"]),
            version=str(d["version"]),
        )
        if kin is not None:
            cmap.check_matches(kin, solver, source=p)
        return cmap

    def check_matches(
        self, kin: ArmKinematics, solver: IKSolver | None = None, *, source: str = "<map>"
    ) -> None:
        """Raise ``ModelFileError`` if this map was not built for ``kin`` (and ``solver``)."""
        expected: list[tuple[str, object, object]] = [
            ("robot", self.robot, kin.robot.name),
            ("arm", self.arm, kin.side),
            ("kinematics_hash", self.kinematics_hash, kinematics_hash(kin)),
        ]
        if solver is not None:
            expected += [
                ("solver", self.solver, _solver_name(solver)),
                ("solver_step", self.solver_step, _solver_step(solver)),
                ("model_hash", self.model_hash, _model_hash(kin, solver)),
            ]
        for name, stored, current in expected:
            same = (
                np.isclose(stored, current, rtol=0, atol=1e-12)  # type: ignore[arg-type]
                if isinstance(stored, float)
                else stored == current
            )
            if not same:
                raise ModelFileError(
                    source,
                    f"stale capability map: {name} is {stored!r} in the file but "
                    f"{current!r} now; delete the file to rebuild it",
                )


_FIELDS = (
    "format_version",
    "grid",
    "origin",
    "resolution",
    "n_orientations",
    "torso",
    "torso_axis",
    "radius",
    "seed",
    "arm",
    "robot",
    "solver",
    "solver_step",
    "kinematics_hash",
    "model_hash",
    "version",
)


def cache_path(
    kin: ArmKinematics,
    solver: IKSolver,
    cache_dir: str | os.PathLike[str] | None = None,
    *,
    resolution: float = 0.05,
    n_orientations: int = 64,
    torso: float = 0.0,
    radius: float | None = None,
    seed: int = 0,
) -> Path:
    """``cache_dir/capability_<arm>_<res>_<n>_<hash>.npz`` for these build arguments.

    The hash covers the arm's kinematics, the solver and every build argument
    that changes the map (torso, radius, seed), so two differently built maps
    never share a name.
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    r = arm_reach(kin) + 0.05 if radius is None else float(radius)
    key = json.dumps(
        [_model_hash(kin, solver), float(resolution), int(n_orientations), float(torso), r, seed]
    )
    digest = hashlib.sha256(key.encode()).hexdigest()[:12]
    return root / f"capability_{kin.side}_{resolution:g}_{n_orientations}_{digest}.npz"


def cached(
    kin: ArmKinematics,
    solver: IKSolver,
    cache_dir: str | os.PathLike[str] | None = None,
    **build_kw: object,
) -> CapabilityMap:
    """The capability map for ``kin``/``solver``, read from the cache or built and saved.

    ``build_kw`` are :meth:`CapabilityMap.build`'s keywords (``progress`` is
    used only when building). ``cache_dir`` defaults to :func:`default_cache_dir`.
    A cached file that does not match the current arm or solver raises
    ``ModelFileError`` rather than being silently used.
    """
    progress = build_kw.pop("progress", None)
    path = cache_path(kin, solver, cache_dir, **build_kw)  # type: ignore[arg-type]
    if path.is_file():
        return CapabilityMap.load(path, kin, solver)
    cmap = CapabilityMap.build(kin, solver, progress=progress, **build_kw)  # type: ignore[arg-type]
    cmap.save(path)
    return cmap


__all__ = [
    "CapabilityMap",
    "arm_reach",
    "cache_path",
    "cached",
    "default_cache_dir",
    "kinematics_hash",
    "sample_orientations",
    "shoulder_origin",
]
