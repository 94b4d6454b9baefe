"""The hospital gown: its sleeves as open cloth tubes, and the stretch between its shoulders.

Dimensions of a one-size adult hospital gown (short sleeve). The dissertation
gives only the stretch between the shoulders (maximum 0.5 m, §4.3.5); the
original optimizer's soft limit is 0.46 m with 0.04 m of tolerated excess
(original_system.md §9). The sleeve dimensions are typical of such gowns
(armhole about 54 cm round, sleeve opening about 42 cm, sleeve 32 cm long) and
are parameters: the feasibility study re-simulates with them varied.

A sleeve is an open tube of ``n_around x n_along`` vertices, its first ring the
armhole (the opening the hand enters first, held by the gripper at its top
edge) and its last ring the cuff, tapering linearly between them. The mesh
has no near-zero-area triangles and its edge lengths are about 2 cm, well
above the 3 mm vertex radius (mujoco_cloth_notes.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class GownSpec:
    """A hospital gown's sleeve and shoulders.

    Attributes:
        armhole_circumference: the sleeve's opening at the shoulder [m].
        cuff_circumference: the sleeve's far opening [m].
        sleeve_length: armhole to cuff along the sleeve [m].
        areal_density: mass per area of the fabric [kg/m^2] (cotton-polyester
            gown fabric, about 150 g/m^2).
        shoulder_stretch_soft: the distance between the gown's shoulders the
            optimizer allows without cost [m] (original: 0.46).
        shoulder_stretch_hard: the distance beyond which the gown cannot
            stretch [m] (the gown measured in the dissertation: 0.50).
    """

    armhole_circumference: float = 0.54
    cuff_circumference: float = 0.42
    sleeve_length: float = 0.32
    areal_density: float = 0.15
    shoulder_stretch_soft: float = 0.46
    shoulder_stretch_hard: float = 0.50

    def __post_init__(self) -> None:
        from taskcentric.errors import InvalidInputError

        for name in ("armhole_circumference", "cuff_circumference", "sleeve_length",
                     "areal_density"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise InvalidInputError(f"gown.{name}", v, "a finite number > 0")
        if not 0 < self.shoulder_stretch_soft <= self.shoulder_stretch_hard:
            raise InvalidInputError("gown.shoulder_stretch_soft", self.shoulder_stretch_soft,
                                    f"in (0, shoulder_stretch_hard = "
                                    f"{self.shoulder_stretch_hard:g}] m")

    @property
    def armhole_radius(self) -> float:
        """[m]"""
        return self.armhole_circumference / (2 * math.pi)

    @property
    def cuff_radius(self) -> float:
        """[m]"""
        return self.cuff_circumference / (2 * math.pi)

    def sleeve_mass(self) -> float:
        """The sleeve's mass [kg] (its area times the areal density)."""
        mean_c = 0.5 * (self.armhole_circumference + self.cuff_circumference)
        return mean_c * self.sleeve_length * self.areal_density


def stretch_excess(distance: float, gown: GownSpec) -> float:
    """How far [m] a shoulder-to-sleeve distance exceeds the soft stretch limit (>= 0)."""
    return max(0.0, float(distance) - gown.shoulder_stretch_soft)


def stretch_infeasible(distance: float, gown: GownSpec) -> bool:
    """True when a shoulder-to-sleeve distance exceeds the hard stretch limit."""
    return float(distance) > gown.shoulder_stretch_hard


@dataclass(frozen=True)
class SleeveMesh:
    """The tube in its own frame [m]: axis along +x from the armhole ring (x = 0) to the cuff;
    angle 0 of every ring at +z (the top), increasing toward +y.

    Attributes:
        vertices: (n_along * n_around, 3); vertex ``j * n_around + i`` is point ``i``
            of ring ``j``.
        faces: (2 * (n_along - 1) * n_around, 3) triangles.
        n_around, n_along: the grid.
        angles: (n_around,) angle of point ``i`` from the top [rad].
        radii: (n_along,) radius of each ring [m].
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    n_around: int
    n_along: int
    angles: NDArray[np.float64]
    radii: NDArray[np.float64]

    def ring(self, j: int) -> NDArray[np.int64]:
        """Vertex indices of ring ``j`` (0 = armhole)."""
        return np.arange(j * self.n_around, (j + 1) * self.n_around)


def sleeve_mesh(gown: GownSpec, n_around: int = 24, spacing: float = 0.022) -> SleeveMesh:
    """The open tube of ``gown``'s sleeve with ``n_around`` points per ring and rings
    about ``spacing`` [m] apart."""
    n_along = max(3, int(round(gown.sleeve_length / spacing)) + 1)
    angles = 2 * math.pi * np.arange(n_around) / n_around
    xs = np.linspace(0.0, gown.sleeve_length, n_along)
    radii = np.linspace(gown.armhole_radius, gown.cuff_radius, n_along)
    verts = np.empty((n_along * n_around, 3))
    for j, (x, r) in enumerate(zip(xs, radii, strict=True)):
        verts[j * n_around:(j + 1) * n_around] = np.column_stack(
            [np.full(n_around, x), r * np.sin(angles), r * np.cos(angles)])
    faces = []
    for j in range(n_along - 1):
        for i in range(n_around):
            a = j * n_around + i
            b = j * n_around + (i + 1) % n_around
            faces += [(a, b, b + n_around), (a, b + n_around, a + n_around)]
    return SleeveMesh(verts, np.asarray(faces, dtype=np.int64), n_around, n_along, angles, radii)
