"""Kinematic isotropy (Eq. 2.2) and joint-limit-weighted kinematic isotropy (Eq. 2.5-2.7).

All functions take batches: Jacobians ``(n, 6, n_joints)``, joints ``(n, n_joints)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

ETA = 0.5
ZETA = 1.0 / 20.0
MIN_WEIGHT = 0.001  # the original clamps each weight here


def kinematic_isotropy(J: FloatArray) -> FloatArray:
    """Eq. 2.2: ``det(J J^T)^(1/a) / (trace(J J^T) / a)`` with ``a`` task dimensions.

    In ``[0, 1]``; 1 when all singular values of ``J`` are equal. ``(n,)``.
    """
    return _isotropy(J @ np.swapaxes(J, -1, -2))


def _isotropy(A: FloatArray) -> FloatArray:
    a = A.shape[-1]
    # det of a symmetric PSD matrix through its eigenvalues: stable near singular
    ev = np.clip(np.linalg.eigvalsh(A), 0.0, None)
    tr = ev.sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        geo = np.exp(np.log(ev).mean(axis=-1))
        out = np.where(tr > 0, geo / (tr / a), 0.0)
    return np.nan_to_num(out, nan=0.0)


def joint_limit_weights(
    q: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    *,
    eta: float = ETA,
    zeta: float = ZETA,
) -> FloatArray:
    """Eq. 2.5-2.6: ``t_i = 1 - eta^kappa`` per joint, ``(n, n_joints)``.

    ``kappa = (q_r - |q_r - q + q^-|) / (zeta q_r) + 1`` with half range
    ``q_r``. ``t`` is 0.5 at a limit (with ``eta = 0.5``) and ~1 mid-range.
    Joints with an infinite limit (continuous rolls) get ``t = 1``.
    """
    q = np.asarray(q, dtype=float)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    finite = np.isfinite(lower) & np.isfinite(upper)
    lo = np.where(finite, lower, 0.0)
    hi = np.where(finite, upper, 1.0)
    qr = 0.5 * (hi - lo)
    kappa = (qr - np.abs(qr - q + lo)) / (zeta * qr) + 1.0
    t = 1.0 - eta ** np.maximum(kappa, 0.0)
    t = np.maximum(t, MIN_WEIGHT)
    return np.where(finite, t, 1.0)


def jlwki(
    J: FloatArray,
    q: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    *,
    eta: float = ETA,
    zeta: float = ZETA,
) -> FloatArray:
    """Eq. 2.7: kinematic isotropy of ``J T J^T`` with ``T = diag(t)``, ``(n,)``."""
    t = joint_limit_weights(q, lower, upper, eta=eta, zeta=zeta)
    JT = J * t[:, None, :]
    return _isotropy(JT @ np.swapaxes(J, -1, -2))
