"""Poses and homogeneous transforms, batched where it matters.

A transform named ``a_T_b`` is a ``(..., 4, 4)`` array mapping points in frame
``b`` to frame ``a``. Quaternions are ``(x, y, z, w)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Pose:
    """A rigid pose: ``position`` [m], ``(3,)``; ``quaternion_xyzw``, ``(4,)``, unit."""

    position: tuple[float, float, float]
    quaternion_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    def matrix(self) -> FloatArray:
        """The ``(4, 4)`` homogeneous matrix of this pose."""
        return make_transform(self.position, quat_xyzw_to_matrix(self.quaternion_xyzw))

    @staticmethod
    def from_matrix(T: ArrayLike) -> Pose:
        T = np.asarray(T, dtype=float)
        q = matrix_to_quat_xyzw(T[:3, :3])
        return Pose(tuple(float(v) for v in T[:3, 3]), tuple(float(v) for v in q))


def make_transform(position: ArrayLike, rotation: ArrayLike | None = None) -> FloatArray:
    """Homogeneous transforms from positions ``(..., 3)`` and rotations ``(..., 3, 3)``."""
    p = np.asarray(position, dtype=float)
    R = (
        np.broadcast_to(np.eye(3), p.shape[:-1] + (3, 3))
        if rotation is None
        else np.asarray(rotation, dtype=float)
    )
    shape = np.broadcast_shapes(p.shape[:-1], R.shape[:-2])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def invert_transform(T: ArrayLike) -> FloatArray:
    """Inverse of rigid transforms ``(..., 4, 4)``."""
    T = np.asarray(T, dtype=float)
    R = T[..., :3, :3]
    Rt = np.swapaxes(R, -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def quat_xyzw_to_matrix(q: ArrayLike) -> FloatArray:
    """Rotation matrices ``(..., 3, 3)`` from quaternions ``(..., 4)`` (x, y, z, w)."""
    q = np.asarray(q, dtype=float)
    return Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(q.shape[:-1] + (3, 3))


def matrix_to_quat_xyzw(R: ArrayLike) -> FloatArray:
    """Quaternions ``(..., 4)`` (x, y, z, w, with w >= 0) from rotations ``(..., 3, 3)``."""
    R = np.asarray(R, dtype=float)
    q = Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat()
    q = np.where(q[:, 3:4] < 0, -q, q)
    return q.reshape(R.shape[:-2] + (4,))


def quat_xyzw_to_wxyz(q: ArrayLike) -> FloatArray:
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 3:4], q[..., :3]], axis=-1)


def quat_wxyz_to_xyzw(q: ArrayLike) -> FloatArray:
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., 0:1]], axis=-1)


def rot_x(a: ArrayLike) -> FloatArray:
    """Rotations about x by angles ``a`` [rad], ``(..., 3, 3)``."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([o, z, z, z, c, -s, z, s, c], axis=-1).reshape(a.shape + (3, 3))


def rot_y(a: ArrayLike) -> FloatArray:
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([c, z, s, z, o, z, -s, z, c], axis=-1).reshape(a.shape + (3, 3))


def rot_z(a: ArrayLike) -> FloatArray:
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([c, -s, z, s, c, z, z, z, o], axis=-1).reshape(a.shape + (3, 3))


def rotation_angle(R_a: ArrayLike, R_b: ArrayLike) -> FloatArray:
    """Angle [rad] of the relative rotation between ``R_a`` and ``R_b``, ``(...)``."""
    R = np.einsum("...ji,...jk->...ik", np.asarray(R_a), np.asarray(R_b))
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def wrap_angle(a: ArrayLike) -> FloatArray:
    """Angles wrapped into ``(-pi, pi]``."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)
