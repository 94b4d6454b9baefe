"""Closed-form, batched PR2 arm IK and FK in numpy, sweeping the shoulder pan.

Geometry in ``base_link`` (pr2_kinematics.yaml, ``left_arm`` and ``arm_derived``):
every joint origin has rpy 0, so with ``c = (-0.05, +/-0.188, 0.739675 + torso)``

    base_T_tool = T(c) Rz(q1) T(0.1 x) Ry(q2) Rx(q3) T(0.4 x) Ry(q4) T(0.321 x)
                  Rx(q5) Ry(q6) Rx(q7) T(0.18 x)

Lift (y) and upper-arm roll (x) intersect at the shoulder point; forearm roll,
wrist flex and wrist roll intersect at the wrist centre (spherical wrist). With
the pan fixed, the shoulder point is fixed and the remaining arm is a
3R position chain + 3R spherical wrist, solved in closed form: 2 elbow x 2
shoulder x 2 wrist = up to 8 solutions per pan value.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taskcentric.errors import InvalidInputError
from taskcentric.kinematics.base import Arm, IKBatchResult
from taskcentric.kinematics.pr2_limits import JointLimits, check_arm, check_goals, sweep_values
from taskcentric.spatial import rot_x, rot_y, rot_z, wrap_angle

FloatArray = NDArray[np.float64]

SHOULDER_Y: dict[Arm, float] = {"left": 0.188, "right": -0.188}
PAN_AXIS_X = -0.05  # [m] torso_lift_joint origin x in base_link
PAN_HEIGHT = 0.739675  # [m] pan origin z in base_link at torso 0
PAN_TO_LIFT = 0.1  # [m]
UPPER_ARM = 0.4  # [m] shoulder point -> elbow
FOREARM = 0.321  # [m] elbow -> wrist centre
WRIST_TO_TOOL = 0.18  # [m] wrist centre -> gripper tool frame, along wrist-roll x

# Below these the closed form divides by ~0: the branch is dropped (wrist centre on the
# lift axis) or switched to its singular form (elbow straight, wrist flex ~ 0).
_EPS_ELBOW = 1e-12
_EPS_STRAIGHT = 1e-9  # [m] lateral wrist offset tolerated when the elbow is straight
_EPS_SHOULDER = 1e-18
_EPS_WRIST = 1e-8  # balances atan2 noise (1e-16 / sin) against the singular form (2 sin)
_SLACK = 1e-10  # rounding slack on |cos| <= 1 and |sin| <= 1 tests
_CHUNK_GOALS = 2048


def _pan_origin(arm: Arm, torso: FloatArray) -> FloatArray:
    """``(n, 3)`` shoulder-pan origin [m] in base_link at torso heights ``(n,)``."""
    c = np.empty(torso.shape + (3,))
    c[..., 0] = PAN_AXIS_X
    c[..., 1] = SHOULDER_Y[arm]
    c[..., 2] = PAN_HEIGHT + torso
    return c


def pr2_arm_fk(arm: Arm, torso: float | ArrayLike, q: ArrayLike) -> FloatArray:
    """``base_T_tool`` ``(n, 4, 4)`` of the gripper tool frame for arm configurations.

    Args:
        arm: ``"left"`` or ``"right"``.
        torso: torso lift [m], scalar or ``(n,)``.
        q: ``(n, 7)`` arm joint values [rad] (a single ``(7,)`` gives ``(1, 4, 4)``).
    """
    arm = check_arm(arm)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if q.ndim != 2 or q.shape[1] != 7:
        raise InvalidInputError("q shape", q.shape, "(n, 7)")
    n = q.shape[0]
    t = np.asarray(torso, dtype=float)
    if t.ndim > 1 or (t.ndim == 1 and t.shape[0] != n):
        raise InvalidInputError("torso shape", t.shape, f"a scalar or ({n},)")
    t = np.broadcast_to(t, (n,))
    R = rot_z(q[:, 0])
    p = _pan_origin(arm, t) + PAN_TO_LIFT * R[:, :, 0]
    R = R @ rot_y(q[:, 1]) @ rot_x(q[:, 2])
    p = p + UPPER_ARM * R[:, :, 0]
    R = R @ rot_y(q[:, 3])
    p = p + FOREARM * R[:, :, 0]
    R = R @ rot_x(q[:, 4]) @ rot_y(q[:, 5]) @ rot_x(q[:, 6])
    p = p + WRIST_TO_TOOL * R[:, :, 0]
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = R
    T[:, :3, 3] = p
    T[:, 3, 3] = 1.0
    return T


def _rows_rz_t(c, s, M):
    """Rows of ``Rz^T M`` for ``M`` given as rows ``(m0, m1, m2)``."""
    m0, m1, m2 = M
    return c * m0 + s * m1, c * m1 - s * m0, m2


def _rows_ry_t(c, s, M):
    m0, m1, m2 = M
    return c * m0 - s * m2, m1, s * m0 + c * m2


def _rows_rx_t(c, s, M):
    m0, m1, m2 = M
    return m0, c * m1 + s * m2, c * m2 - s * m1


def solve_all_branches(
    arm: Arm, base_T_tool: FloatArray, torso: FloatArray, pans: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Every closed-form branch for every goal and pan value, before limit filtering.

    Args:
        arm: ``"left"`` or ``"right"``.
        base_T_tool: ``(n, 4, 4)`` goals in base_link.
        torso: ``(n,)`` torso lift [m].
        pans: ``(m,)`` shoulder-pan values [rad].

    Returns:
        ``q`` ``(n, m, 8, 7)`` [rad], angles in ``(-pi, pi]`` except the pan, which is
        the sample itself, and ``valid`` ``(n, m, 8)``: the branch exists (reachable,
        not singular). Invalid rows hold finite filler values, never NaN.
    """
    a, b = UPPER_ARM, FOREARM
    Rt = base_T_tool[:, :3, :3]
    wrist = base_T_tool[:, :3, 3] - WRIST_TO_TOOL * Rt[:, :, 0]
    d = wrist - _pan_origin(arm, torso)  # (n, 3)
    c1, s1 = np.cos(pans), np.sin(pans)  # (m,)
    # Shoulder point -> wrist centre in the pan-link frame, (n, m).
    ux = c1 * d[:, :1] + s1 * d[:, 1:2] - PAN_TO_LIFT
    uy = c1 * d[:, 1:2] - s1 * d[:, :1]
    uz = np.broadcast_to(d[:, 2:3], ux.shape)

    # Elbow from the law of cosines; branch axis e (size 2) appended: (n, m, 2).
    c4 = (ux * ux + uy * uy + uz * uz - a * a - b * b) / (2 * a * b)
    reach = np.abs(c4) <= 1.0 + _SLACK
    c4 = np.clip(c4, -1.0, 1.0)
    s4 = np.sqrt(1.0 - c4 * c4)[..., None] * np.array([1.0, -1.0])
    c4 = np.broadcast_to(c4[..., None], s4.shape)
    q4 = np.arctan2(s4, c4)
    A = a + b * c4  # wrist centre in the upper-arm frame is (A, 0, B)
    B = -b * s4

    # Roll from the lateral component: u_y = -sin(q3) B; shoulder branch s: (n, m, 2, 2).
    # With the elbow straight (B = 0) the roll is free: take q3 = 0 and pi, as the two
    # shoulder branches, provided the wrist centre is on the lift-frame x-z plane.
    ok_B = np.abs(B) > _EPS_ELBOW
    s3 = np.where(ok_B, -uy[..., None] / np.where(ok_B, B, 1.0), 0.0)
    ok_s3 = np.where(ok_B, np.abs(s3) <= 1.0 + _SLACK, np.abs(uy[..., None]) <= _EPS_STRAIGHT)
    s3 = np.clip(s3, -1.0, 1.0)
    c3 = np.sqrt(1.0 - s3 * s3)[..., None] * np.array([1.0, -1.0])
    s3 = np.broadcast_to(s3[..., None], c3.shape)
    q3 = np.arctan2(s3, c3)
    # Lift: (ux, uz) = Ry(q2) applied in the x-z plane to (A, c3 B).
    A2, C2 = A[..., None], c3 * B[..., None]
    uxb, uzb = ux[..., None, None], uz[..., None, None]
    q2 = np.arctan2(C2 * uxb - A2 * uzb, A2 * uxb + C2 * uzb)
    ok_lift = (ux * ux + uz * uz > _EPS_SHOULDER)[..., None, None]
    valid = reach[..., None, None] & ok_s3[..., None] & ok_lift  # (n, m, 2, 2)

    # Wrist rotation Rx(q5) Ry(q6) Rx(q7) = R_04^T R_target, row by row.
    rows = tuple(Rt[:, None, i, :] for i in range(3))  # each (n, 1, 3)
    rows = _rows_rz_t(c1[:, None], s1[:, None], rows)  # (n, m, 3)
    rows = tuple(r[:, :, None, None, :] for r in rows)
    q5, q6, q7 = _wrist(rows, q2[..., None], q3[..., None], c4[..., None, None],
                        s4[..., None, None])  # (n, m, 2, 2, 2)

    return _pack((pans[None, :, None, None, None], q2[..., None], q3[..., None],
                  q4[..., None, None], q5, q6, q7), valid)


def _pack(parts, valid):
    """The seven joint arrays (each broadcastable to the wrist's ``(n, m, 2, 2, 2)``)
    into ``q`` ``(n, m, 8, 7)`` and ``valid`` ``(n, m, 8)`` (``valid`` per shoulder
    and elbow branch, shared by both wrist branches)."""
    shape = parts[5].shape  # q6: (n, m, 2, 2, 2)
    q = np.empty(shape + (7,))
    for i, part in enumerate(parts):
        q[..., i] = part
    n, m = shape[:2]
    valid = np.broadcast_to(valid[..., None], shape)
    return q.reshape(n, m, 8, 7), valid.reshape(n, m, 8)


def _wrist(rows, q2, q3, c4, s4):
    """Wrist angles of both branches from the target rotation's rows already turned
    into the pan frame: R_x(q5) R_y(q6) R_x(q7) = (R_z(q1) R_y(q2) R_x(q3) R_y(q4))^T R.

    ``R = [[c6, s6 s7, s6 c7], [s5 s6, ., .], [-c5 s6, ., .]]``; the last axis of
    the results is the wrist branch (sign of s6). At s6 = 0 only q5 +/- q7 is
    defined; like ikfast, all of it goes into q5 and q7 = 0.
    """
    rows = _rows_ry_t(np.cos(q2), np.sin(q2), rows)
    rows = _rows_rx_t(np.cos(q3), np.sin(q3), rows)
    rows = _rows_ry_t(c4, s4, rows)
    r00, r01, r02 = rows[0][..., 0], rows[0][..., 1], rows[0][..., 2]
    r10, r11 = rows[1][..., 0], rows[1][..., 1]
    r20, r21 = rows[2][..., 0], rows[2][..., 1]
    w = np.array([1.0, -1.0])
    s6_abs = np.hypot(r10, r20)[..., None]
    q6 = np.arctan2(s6_abs * w, r00[..., None])
    singular = s6_abs < _EPS_WRIST
    q5 = np.where(
        singular,
        np.arctan2(r21, r11)[..., None],
        np.arctan2(w * r10[..., None], -w * r20[..., None]),
    )
    q7 = np.where(singular, 0.0, np.arctan2(w * r01[..., None], w * r02[..., None]))
    return q5, q6, q7


def solve_roll_branches(
    arm: Arm, base_T_tool: FloatArray, torso: FloatArray, rolls: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Every closed-form branch for every goal and UPPER-ARM-ROLL value (ikfast's free
    joint), before limit filtering: ``q`` ``(n, m, 8, 7)`` and ``valid`` ``(n, m, 8)``.

    With the roll fixed, the wrist centre ``d`` (from the pan origin) satisfies, in
    the pan frame, ``rho - L = c2 A + s2 c3 B``, ``sigma = -s3 B``,
    ``d_z = -s2 A + c2 c3 B`` with ``A = a + b c4``, ``B = -b s4``,
    ``rho = c1 d_x + s1 d_y`` and ``sigma = c1 d_y - s1 d_x`` (``rho^2 + sigma^2 =
    h^2 = d_x^2 + d_y^2``). The norm of the first gives ``rho`` linear in ``c4``,
    and ``rho^2 + sigma^2 = h^2`` a quadratic in ``c4``: two elbow roots, each with
    both signs of ``s4``; then pan from ``(rho, sigma)``, lift from a planar
    rotation, and the spherical wrist's two branches.
    """
    a, b, L = UPPER_ARM, FOREARM, PAN_TO_LIFT
    Rt = base_T_tool[:, :3, :3]
    wrist = base_T_tool[:, :3, 3] - WRIST_TO_TOOL * Rt[:, :, 0]
    d = wrist - _pan_origin(arm, torso)  # (n, 3)
    dx, dy, dz = d[:, 0:1], d[:, 1:2], d[:, 2:3]  # (n, 1)
    h2 = dx * dx + dy * dy
    c3, s3 = np.cos(rolls)[None, :], np.sin(rolls)[None, :]  # (1, m)
    k = a * b / L
    rho0 = (h2 + L * L + dz * dz - a * a - b * b) / (2 * L)  # (n, 1)
    beta = s3 * b  # (1, m)
    qa = k * k - beta * beta  # > 0: k = 1.284 > b
    qb = -2.0 * rho0 * k
    qc = rho0 * rho0 + beta * beta - h2
    disc = qb * qb - 4 * qa * qc  # (n, m)
    ok_disc = disc >= -_SLACK
    sq = np.sqrt(np.maximum(disc, 0.0))[..., None] * np.array([1.0, -1.0])
    c4 = (-qb[..., None] - sq) / (2 * qa[..., None])  # (n, m, 2): elbow roots
    ok_c4 = np.abs(c4) <= 1.0 + _SLACK
    c4 = np.clip(c4, -1.0, 1.0)
    s4 = np.sqrt(1.0 - c4 * c4)[..., None] * np.array([1.0, -1.0])  # (n, m, 2, 2)
    c4 = np.broadcast_to(c4[..., None], s4.shape)
    rho = rho0[..., None, None] - k * c4
    sigma = beta[..., None, None] * s4
    phi = np.arctan2(dy, dx)[..., None, None]  # (n, 1, 1, 1)
    q1 = phi + np.arctan2(-sigma, rho)
    ok_h = (h2 > _EPS_SHOULDER)[..., None, None]
    A = a + b * c4
    B = -b * s4
    C = np.broadcast_to(c3[..., None, None], B.shape) * B
    ux, uz = rho - L, np.broadcast_to(dz[..., None, None], rho.shape)
    q2 = np.arctan2(C * ux - A * uz, A * ux + C * uz)
    q3 = np.broadcast_to(rolls[None, :, None, None], q2.shape)
    q4 = np.arctan2(s4, c4)
    valid = (
        ok_disc[..., None, None] & ok_c4[..., None] & ok_h & (ux * ux + uz * uz > _EPS_SHOULDER)
    )  # (n, m, 2, 2)
    c1, s1 = np.cos(q1), np.sin(q1)
    rows = tuple(Rt[:, None, None, None, i, :] for i in range(3))  # (n, 1, 1, 1, 3)
    cc, ss = c1[..., None], s1[..., None]
    m0, m1, m2 = rows
    rows = (cc * m0 + ss * m1, cc * m1 - ss * m0, np.broadcast_to(m2, (cc * m0).shape))
    q5, q6, q7 = _wrist(rows, q2[..., None], q3[..., None], c4[..., None], s4[..., None])
    return _pack((wrap_angle(q1)[..., None], q2[..., None], q3[..., None], q4[..., None],
                  q5, q6, q7), valid)


class Pr2AnalyticIK:
    """All in-limit PR2 arm IK solutions, closed form, batched over goals and sweep samples.

    ``sweep="roll"`` sweeps upper-arm roll, ikfast's free joint, and returns
    exactly ikfast's solutions at the same roll values (tested); it is what the
    package uses (``make_solver("pr2_analytic", ...)``). ``sweep="pan"``, this
    class's default, sweeps shoulder pan instead.

    Args:
        arm: ``"left"`` or ``"right"``.
        lower: ``(7,)`` lower joint limits [rad].
        upper: ``(7,)`` upper joint limits [rad].
        continuous: ``(7,)`` which joints are continuous (wrapped, never limit-checked).
        pan_step: spacing of the sweep [rad] (of the roll or the pan, as ``sweep``
            says); it covers the joint's whole range with both ends included.
        pan_values: explicit samples [rad] of the swept joint instead.
        sweep: ``"roll"`` or ``"pan"``: which joint is the free one.
        refine_step: goals the sweep finds no in-limit solution for are solved
            again with this finer pan spacing [rad] (``None``: no second pass).
            Parameterized by pan, the self-motion of some goals spans a narrow
            pan window that a 0.1 rad grid steps over although an upper-arm-roll
            sweep at 0.1 rad finds it (measured: 20 % of the reachable goals of
            the reach benchmark); the second pass at 0.025 rad recovers them.

    Goals whose wrist centre lies beyond the arm's reach from the pan axis
    (0.1 + 0.4 + 0.321 m) are rejected before any branch is computed.
    """

    n_joints = 7

    def __init__(
        self,
        arm: Arm,
        lower: ArrayLike,
        upper: ArrayLike,
        continuous: Sequence[bool] | ArrayLike,
        pan_step: float = 0.1,
        pan_values: ArrayLike | None = None,
        refine_step: float | None = 0.025,
        sweep: str = "pan",
    ) -> None:
        self.arm: Arm = check_arm(arm)
        if sweep not in ("roll", "pan"):
            raise InvalidInputError("sweep", sweep, choices=("roll", "pan"))
        self.sweep = sweep
        self._branches = solve_roll_branches if sweep == "roll" else solve_all_branches
        self._joint = 2 if sweep == "roll" else 0
        self.limits = JointLimits(lower, upper, continuous)
        if self.limits.n_joints != 7:
            raise InvalidInputError("number of joint limits", self.limits.n_joints, "7")
        self.pan_step = pan_step
        j = self._joint
        if pan_values is None:
            self.pan_values = sweep_values(self.limits.lower[j], self.limits.upper[j], pan_step)
        else:
            self.pan_values = np.atleast_1d(np.asarray(pan_values, dtype=float))
            if self.pan_values.ndim != 1 or self.pan_values.size == 0:
                raise InvalidInputError("pan_values", pan_values, "a non-empty 1-D array [rad]")

        if refine_step is not None and not 0.0 < refine_step < pan_step:
            raise InvalidInputError("refine_step", refine_step, f"in (0, pan_step={pan_step})")
        self.refine_values = (
            None
            if refine_step is None or pan_values is not None
            else (sweep_values(self.limits.lower[j], self.limits.upper[j], refine_step))
        )
        self._pan_origin_y = 0.188 if self.arm == "left" else -0.188

    def _within_reach(self, T: np.ndarray, t: np.ndarray) -> np.ndarray:
        wrist = T[:, :3, 3] - WRIST_TO_TOOL * T[:, :3, 0]
        d = wrist - np.stack(
            [np.full_like(t, PAN_AXIS_X), np.full_like(t, self._pan_origin_y), PAN_HEIGHT + t],
            axis=1,
        )
        return np.einsum("ij,ij->i", d, d) <= (PAN_TO_LIFT + UPPER_ARM + FOREARM + 1e-9) ** 2

    def _solve_grid(
        self, T: np.ndarray, t: np.ndarray, goals: np.ndarray, pans: np.ndarray
    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        qs, idx = [], []
        for start in range(0, goals.shape[0], _CHUNK_GOALS):
            g = goals[start : start + _CHUNK_GOALS]
            q, valid = self._branches(self.arm, T[g], t[g], pans)
            q, in_limits = self.limits.apply(q)
            keep = valid & in_limits
            qs.append(q[keep])
            idx.append(g[np.nonzero(keep)[0]])
        return qs, idx

    def solve(self, base_T_tool: ArrayLike, torso: float | ArrayLike) -> IKBatchResult:
        """All in-limit solutions for goals ``(n, 4, 4)`` in base_link at torso [m]."""
        T, t = check_goals(base_T_tool, torso)
        goals = np.flatnonzero(self._within_reach(T, t))
        qs, idx = self._solve_grid(T, t, goals, self.pan_values)
        if self.refine_values is not None and goals.size:
            found = np.zeros(T.shape[0], dtype=bool)
            for i in idx:
                found[i] = True
            missing = goals[~found[goals]]
            if missing.size:
                q2, i2 = self._solve_grid(T, t, missing, self.refine_values)
                qs += q2
                idx += i2
        if not qs:
            return IKBatchResult(np.empty((0, 7)), np.empty(0, dtype=np.int64), int(T.shape[0]))
        q = np.concatenate(qs)
        gi = np.concatenate(idx).astype(np.int64)
        order = np.argsort(gi, kind="stable")
        return IKBatchResult(q[order], gi[order], int(T.shape[0]))
