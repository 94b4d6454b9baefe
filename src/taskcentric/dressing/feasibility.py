"""The feasibility space of the sleeve-pulling policy over arm poses (issue 11, deliverable 3).

The original (dissertation §4.3.5, original_system.md §9) labelled arm poses by
cloth simulation and answered "can the policy dress this pose?" with a
radius-neighbour rule: a pose is rejected when a labelled pose within 7.5 deg of it
(in the four arm angles) is not a success, and is feasible otherwise, also when no
labelled pose lies that close (:class:`RadiusRule`). Its labels were never released;
this module makes them again, with a designed set of poses
(:mod:`taskcentric.dressing.feasibility_store`) instead of a dense grid.

The unit (:func:`simulate_pose`): one whole-arm pull of the policy
(``sleeve_trajectory(arm, "whole_arm", DEFAULT_OFFSET)``) on participant
``male_50th``'s right arm, with the body and the wheelchair in the scene, at the
labelling mesh :data:`LABEL_PARAMS`. One simulation gives two labels: the forearm
policy's (the whole-arm pull's forearm stage, ``forearm_outcome``) and the
whole-arm policy's (``outcome``). The labels apply to both arms of every
participant by the same angles (the left arm is the right arm's mirror image).

The domain (:func:`in_domain`): the four angles within ``DOF_BOUNDS_DEG``, the
forearm within +-30 deg of the horizontal (the optimizer's rule) and no arm
self-collision (``body.arm_self_collision`` empty, computed here vectorised,
:func:`self_collision_mask`). Poses outside it are never simulated (the
optimizer rejects them anyway) and are infeasible for :class:`FeasibilityModel`.

Subtasks map to heads: ``forearm`` uses the forearm head; ``upper_arm`` and
``whole_arm`` use the whole-arm head (assumption: a pose where the whole arm can
be dressed in one pull also admits pulling the upper arm after the forearm).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from taskcentric.dressing.arm import DOF_BOUNDS_DEG, DOF_NAMES
from taskcentric.dressing.body import segment_distances
from taskcentric.dressing.cloth import ClothParams
from taskcentric.dressing.costs import arm_capsules, arm_directions
from taskcentric.dressing.costs import forearm_elevation_deg as costs_forearm_elevation_deg
from taskcentric.dressing.garment import GownSpec
from taskcentric.dressing.policy import DEFAULT_OFFSET

PARTICIPANT = "male_50th"
SIDE = "right"
LABEL_PARAMS = ClothParams()
"""The labelling cloth: the default 24-point mesh, the one ``dressing plan``'s
validation and ``dressing simulate`` run (6.0 s CPU per whole-arm pull, the shipped
campaign's median). Labels made on a coarser 16-point mesh (unit version 1) disagreed
with the 24-point mesh on 10 % of the whole-arm held-out poses, most of them upper-arm
snags of the coarse mesh; the classifier learnt from them scored 89.3 % against their
own held-out labels and 94.0 % against the 24-point ones
(``docs/dressing/feasibility/README.md``)."""
COARSE_PARAMS = ClothParams(n_around=16, spacing=0.03)
"""The flip study's coarser mesh: 16 points around, 3 cm rings."""
UNIT_VERSION = "feasibility-unit/2"
"""Bump when the simulation unit changes meaning (it is part of every store key)."""
FOREARM_ELEVATION_LIMIT_DEG = 30.0
RADIUS_DEG = 7.5
HEADS: tuple[str, ...] = ("forearm", "whole")
SUBTASK_HEAD: dict[str, str] = {"forearm": "forearm", "upper_arm": "whole", "whole_arm": "whole"}
LOWER = np.array([DOF_BOUNDS_DEG[n][0] for n in DOF_NAMES])
UPPER = np.array([DOF_BOUNDS_DEG[n][1] for n in DOF_NAMES])
DATA_CSV = "feasibility_male_50th.csv"
DATA_META = "feasibility_male_50th.json"


# ---------------------------------------------------------------------- variants
@dataclass(frozen=True)
class Variant:
    """The settings of one simulation: cloth parameters, gown and the tool's offset [m]."""

    name: str
    params: ClothParams = LABEL_PARAMS
    gown: GownSpec = field(default_factory=GownSpec)
    offset: tuple[float, float] = DEFAULT_OFFSET


def _gown_scaled(f: float) -> GownSpec:
    g = GownSpec()
    return replace(g, armhole_circumference=g.armhole_circumference * f,
                   cuff_circumference=g.cuff_circumference * f)


def variants() -> dict[str, Variant]:
    """The labelling setting (``label``) and the label-flip study's one-at-a-time changes."""
    P, off = LABEL_PARAMS, DEFAULT_OFFSET
    vs = [Variant("label"),
          Variant("friction_x0.8", replace(P, friction=P.friction * 0.8)),
          Variant("friction_x1.2", replace(P, friction=P.friction * 1.2)),
          Variant("edge_soft", replace(P, edge_timeconst=0.02)),
          Variant("gown_-5%", gown=_gown_scaled(0.95)),
          Variant("gown_+5%", gown=_gown_scaled(1.05)),
          Variant("offset_z-1cm", offset=(off[0], off[1] - 0.01)),
          Variant("offset_z+1cm", offset=(off[0], off[1] + 0.01)),
          Variant("mesh_16", params=COARSE_PARAMS)]
    return {v.name: v for v in vs}


FLIP_VARIANTS: tuple[str, ...] = tuple(n for n in variants() if n != "label")


def pose_key(q_deg: Sequence[float], variant: str | Variant = "label",
             participant: str = PARTICIPANT) -> str:
    """The store key of one simulation: a digest of the pose (rounded to 1e-3 deg), the
    cloth parameters, the gown, the offset, the participant, the side and the unit's
    version. Stable across runs and machines."""
    v = variants()[variant] if isinstance(variant, str) else variant
    payload = {"q": [round(float(x), 3) + 0.0 for x in q_deg], "params": asdict(v.params),
               "gown": asdict(v.gown), "offset": [round(float(x), 6) for x in v.offset],
               "participant": participant, "side": SIDE, "unit": UNIT_VERSION}
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


# ---------------------------------------------------------------------- the unit
def simulate_pose(q_deg: Sequence[float], variant: str = "label",
                  participant: str = PARTICIPANT) -> dict:
    """One whole-arm pull on ``participant``'s right arm at ``q_deg`` [deg] (body and
    wheelchair in the scene); the store record (no force trace)."""
    from taskcentric.dressing.cloth import build_scene, simulate_pull
    from taskcentric.dressing.participant import load_participant
    from taskcentric.dressing.policy import sleeve_trajectory

    v = variants()[variant]
    t0, c0 = time.perf_counter(), time.process_time()
    person = load_participant(participant)
    q = [float(x) for x in q_deg]
    arm = person.pose(SIDE, q)
    scene = build_scene(arm, sleeve_trajectory(arm, "whole_arm", v.offset), v.gown, v.params,
                        participant=person)
    r, _ = simulate_pull(scene, "whole_arm")
    return {"key": pose_key(q, v, participant), "q": [round(x, 3) for x in q],
            "variant": v.name, "participant": participant, "outcome": r.outcome,
            "reason": r.reason, "forearm_outcome": r.forearm_outcome,
            "forearm_reason": r.forearm_reason, "forearm_ok": r.forearm_outcome == "success",
            "whole_ok": r.outcome == "success", "dressed_fraction": round(r.dressed_fraction, 4),
            "peak_force": round(r.peak_force, 4), "tool_collision": bool(r.tool_collision),
            "stable": bool(r.stable), "steps": int(r.steps),
            "sim_seconds": round(r.sim_seconds, 3),
            "wall_seconds": round(time.perf_counter() - t0, 3),
            "cpu_seconds": round(time.process_time() - c0, 3)}


def run_task(task: Mapping[str, Any]) -> dict:
    """The task function of both executors (local processes and Dask): ``task`` holds
    ``q`` (4,) [deg], ``variant`` and optionally ``participant``."""
    import os

    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    return simulate_pose(task["q"], task.get("variant", "label"),
                         task.get("participant", PARTICIPANT))


# ---------------------------------------------------------------------- kinematics
def forearm_elevation_deg(q_deg: NDArray[np.float64]) -> NDArray[np.float64]:
    """The forearm's angle above the horizontal [deg] of poses (n, 4) (the same on both
    arms: the mirror keeps ``z``; :func:`taskcentric.dressing.costs.forearm_elevation_deg`)."""
    return costs_forearm_elevation_deg(q_deg, SIDE)


def pose_features(q_deg: NDArray[np.float64]) -> NDArray[np.float64]:
    """The learned classifier's features (n, 10): the four angles / 100 deg, the unit
    directions of the upper arm and the forearm (right arm, person frame;
    :func:`taskcentric.dressing.costs.arm_directions`)."""
    q = np.atleast_2d(np.asarray(q_deg, float))
    ua, fa = arm_directions(q, SIDE)
    return np.hstack([q / 100.0, ua, fa])


# ---------------------------------------------------------------------- self-collision
class _Collider:
    """The body's capsules and the wheelchair's boxes of one participant, as arrays."""

    def __init__(self, participant_name: str = PARTICIPANT, side: str = SIDE) -> None:
        from taskcentric.dressing.body import (
            SELF_COLLISION_MARGIN,
            _adjacent,
            body_capsules,
            wheelchair_parts,
        )
        from taskcentric.dressing.participant import load_participant

        person = load_participant(participant_name)
        self.side = side
        self.dims = person.arms[side]
        self.shoulder = person.shoulder(side)
        self.margin = SELF_COLLISION_MARGIN
        caps = body_capsules(person)
        self.b0 = np.array([c.p0 for c in caps])
        self.b1 = np.array([c.p1 for c in caps])
        self.br = np.array([c.radius for c in caps])
        self.bseg = [c.segment for c in caps]
        self.adjacent_ua = np.array([_adjacent("upper_arm", s, side) for s in self.bseg])
        boxes, _ = wheelchair_parts(person)
        self.box_c = np.array([b.centre for b in boxes])
        self.box_h = np.array([b.half for b in boxes])

    def arm_capsules(self, q_deg: NDArray) -> tuple[NDArray, NDArray, NDArray, list[str]]:
        """Arm capsule end points (n, k, 3) x 2, radii (k,) and segments, without the upper
        arm's first piece (as arm_self_collision skips it)."""
        a0, a1, rad, seg = arm_capsules(self.dims, q_deg, self.side, self.shoulder)
        return a0[:, 1:], a1[:, 1:], rad[1:], seg[1:]

    def collides(self, q_deg: NDArray[np.float64], samples: int = 9) -> NDArray[np.bool_]:
        """True where the posed arm passes into the body or the wheelchair (n,).

        A bounding-sphere test (midpoints and half lengths) leaves only the pairs that can
        touch for the exact segment distances, as ``arm_self_collision`` computes them."""
        q = np.atleast_2d(np.asarray(q_deg, float))
        a0, a1, ar, seg = self.arm_capsules(q)
        n, k = a0.shape[:2]
        hit = np.zeros(n, bool)
        # coarse: whole segments (upper arm, forearm, hand, fist) as bounding spheres
        groups = list(dict.fromkeys(seg))
        gi = np.array([groups.index(x) for x in seg])
        first = np.array([seg.index(g) for g in groups])
        last = np.array([len(seg) - 1 - seg[::-1].index(g) for g in groups])
        g0, g1 = a0[:, first], a1[:, last]
        gr = np.array([ar[gi == g].max() for g in range(len(groups))])
        gm = 0.5 * (g0 + g1)
        gh = 0.5 * np.sqrt(np.einsum("ngi,ngi->ng", g1 - g0, g1 - g0))
        bm = 0.5 * (self.b0 + self.b1)
        bh = 0.5 * np.linalg.norm(self.b1 - self.b0, axis=-1)
        skip = np.array([[s == "upper_arm" and adj for adj in self.adjacent_ua] for s in seg])
        diff = gm[:, :, None, :] - bm[None, None]
        reach = gh[:, :, None] + (bh + self.br)[None, None] + gr[None, :, None] - self.margin
        coarse = np.einsum("ngmi,ngmi->ngm", diff, diff) < np.maximum(reach, 0.0) ** 2
        cand = coarse[:, gi, :] & ~skip[None]
        ii, kk, jj = np.nonzero(cand)
        if len(ii):
            d = (segment_distances(a0[ii, kk], a1[ii, kk], self.b0[jj], self.b1[jj])
                 - ar[kk] - self.br[jj])
            np.logical_or.at(hit, ii[d < -self.margin], True)
        if len(self.box_c):
            qm = np.abs(gm[:, :, None, :] - self.box_c) - self.box_h  # (n,g,b,3)
            dm = np.sqrt(np.einsum("ngbi,ngbi->ngb", np.maximum(qm, 0.0), np.maximum(qm, 0.0)))
            dm = dm + np.minimum(qm.max(axis=-1), 0.0)
            cand = (dm - gh[:, :, None] - gr[None, :, None] < -self.margin)[:, gi, :]
            ii, kk, bb = np.nonzero(cand)
            if len(ii):
                t = np.linspace(0.0, 1.0, samples)
                pts = a0[ii, kk][:, None, :] + (a1 - a0)[ii, kk][:, None, :] * t[None, :, None]
                qd = np.abs(pts - self.box_c[bb][:, None, :]) - self.box_h[bb][:, None, :]
                dist = (np.linalg.norm(np.maximum(qd, 0.0), axis=-1)
                        + np.minimum(qd.max(axis=-1), 0.0)).min(axis=1) - ar[kk]
                np.logical_or.at(hit, ii[dist < -self.margin], True)
        return hit


_COLLIDERS: dict[tuple[str, str], _Collider] = {}


def self_collision_mask(q_deg: NDArray[np.float64], participant: str = PARTICIPANT
                        ) -> NDArray[np.bool_]:
    """True where ``participant``'s right arm at ``q_deg`` (n, 4) [deg] self-collides
    (the vectorised ``body.arm_self_collision(...)`` non-empty)."""
    key = (participant, SIDE)
    if key not in _COLLIDERS:
        _COLLIDERS[key] = _Collider(participant, SIDE)
    q = np.atleast_2d(np.asarray(q_deg, float))
    out = np.zeros(len(q), bool)
    for i in range(0, len(q), 4096):  # bounded memory
        out[i:i + 4096] = _COLLIDERS[key].collides(q[i:i + 4096])
    return out


def in_bounds(q_deg: NDArray[np.float64]) -> NDArray[np.bool_]:
    q = np.atleast_2d(np.asarray(q_deg, float))
    return ((q >= LOWER - 1e-9) & (q <= UPPER + 1e-9)).all(axis=1)


def in_domain(q_deg: NDArray[np.float64], participant: str = PARTICIPANT) -> NDArray[np.bool_]:
    """The poses (n, 4) [deg] the study simulates and the model may call feasible: within
    ``DOF_BOUNDS_DEG``, forearm within +-30 deg of horizontal, no self-collision."""
    q = np.atleast_2d(np.asarray(q_deg, float))
    if q.shape[1:] != (4,):
        from taskcentric.errors import InvalidInputError

        raise InvalidInputError("q_deg", f"shape {q.shape}", "an (n, 4) array of arm angles "
                                "(shoulder_x, shoulder_y, shoulder_z, elbow) [deg]")
    ok = in_bounds(q) & np.isfinite(q).all(axis=1)
    ok &= np.abs(forearm_elevation_deg(np.nan_to_num(q))) <= FOREARM_ELEVATION_LIMIT_DEG + 1e-9
    idx = np.flatnonzero(ok)
    if len(idx):
        ok[idx] = ~self_collision_mask(q[idx], participant)
    return ok


def sample_domain(n: int, rng: np.random.Generator, participant: str = PARTICIPANT,
                  ) -> NDArray[np.float64]:
    """``n`` uniformly random poses of the domain (rejection from the box) (n, 4) [deg]."""
    out: list[NDArray] = []
    got = 0
    while got < n:
        q = rng.uniform(LOWER, UPPER, size=(max(4 * (n - got), 256), 4))
        q = q[in_domain(q, participant)]
        out.append(q)
        got += len(q)
    return np.vstack(out)[:n]


def sobol_domain(n: int, seed: int, participant: str = PARTICIPANT) -> NDArray[np.float64]:
    """The first ``n`` points of a scrambled Sobol sequence over the box that fall in the
    domain (n, 4) [deg]."""
    from scipy.stats import qmc

    sob = qmc.Sobol(d=4, scramble=True, seed=seed)
    out: list[NDArray] = []
    got = 0
    while got < n:
        m = int(math.ceil(math.log2(max(8 * (n - got), 64))))
        q = qmc.scale(sob.random_base2(m) if not out else sob.random(2 ** m), LOWER, UPPER)
        q = q[in_domain(q, participant)]
        out.append(q)
        got += len(q)
    return np.vstack(out)[:n]


# ---------------------------------------------------------------------- classifiers
class NeighbourCounts(NamedTuple):
    """Labelled poses within the radius of each query pose, (n,) each."""

    good: NDArray[np.int64]
    all: NDArray[np.int64]


NO_NEIGHBOUR_READINGS: tuple[str, ...] = ("feasible", "infeasible")


class RadiusRule:
    """The 7.5 deg radius-neighbour rule over the four angles (Euclidean [deg]).

    ``no_neighbour="feasible"`` (the default) is the original's rule as it ran
    (original_system.md §9: a pose is rejected if any labelled neighbour within
    ``radius_deg`` is not good): a pose is infeasible only when a labelled neighbour
    within the radius is bad, so a pose with none is feasible.
    ``no_neighbour="infeasible"`` is a stricter reading of ours, not the original's:
    feasible only with at least one labelled neighbour, all of them good.
    :attr:`no_neighbour_fraction_` of the last predict counts the poses with none.
    ``predict_proba``'s column 1 is the share of good neighbours; with none, 1 under the
    original's reading and 0 under ours.
    """

    def __init__(self, radius_deg: float = RADIUS_DEG,
                 no_neighbour: Literal["feasible", "infeasible"] = "feasible") -> None:
        self.radius_deg = radius_deg
        self.no_neighbour = no_neighbour

    def get_params(self, deep: bool = True) -> dict:
        return {"radius_deg": self.radius_deg, "no_neighbour": self.no_neighbour}

    def set_params(self, **kw: Any) -> RadiusRule:
        for k, v in kw.items():
            setattr(self, k, v)
        return self

    def fit(self, X: NDArray, y: NDArray) -> RadiusRule:
        from sklearn.neighbors import NearestNeighbors

        if self.no_neighbour not in NO_NEIGHBOUR_READINGS:
            from taskcentric.errors import InvalidInputError

            raise InvalidInputError("no_neighbour", self.no_neighbour,
                                    choices=NO_NEIGHBOUR_READINGS)
        self.X_ = np.asarray(X, float)
        self.y_ = np.asarray(y).astype(bool)
        self.nn_ = NearestNeighbors(radius=self.radius_deg).fit(self.X_)
        self.classes_ = np.array([False, True])
        return self

    def neighbour_counts(self, X: NDArray) -> NeighbourCounts:
        """The good and all labelled poses within ``radius_deg`` of each pose of ``X``."""
        X = np.asarray(X, float)
        n_good = np.zeros(len(X), np.int64)
        n_all = np.zeros(len(X), np.int64)
        for i in range(0, len(X), 5000):
            ind = self.nn_.radius_neighbors(X[i:i + 5000], return_distance=False)
            n_all[i:i + 5000] = [len(k) for k in ind]
            n_good[i:i + 5000] = [self.y_[k].sum() for k in ind]
        return NeighbourCounts(n_good, n_all)

    def predict_proba(self, X: NDArray) -> NDArray[np.float64]:
        g, a = self.neighbour_counts(X)
        self.no_neighbour_fraction_ = float((a == 0).mean()) if len(a) else 0.0
        empty = 1.0 if self.no_neighbour == "feasible" else 0.0
        p = np.where(a > 0, g / np.maximum(a, 1), empty)
        return np.column_stack([1 - p, p])

    def predict(self, X: NDArray) -> NDArray[np.bool_]:
        g, a = self.neighbour_counts(X)
        self.no_neighbour_fraction_ = float((a == 0).mean()) if len(a) else 0.0
        if self.no_neighbour == "feasible":
            return g == a  # no bad neighbour (none at all included)
        return (a > 0) & (g == a)

    def score(self, X: NDArray, y: NDArray) -> float:
        return float((self.predict(X) == np.asarray(y).astype(bool)).mean())


CANDIDATES: tuple[str, ...] = ("svc_rbf", "gradient_boosting", "mlp")


def _make_estimator(name: str, seed: int = 0):
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.neural_network import MLPClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    if name == "svc_rbf":  # Platt-scaled probabilities (sigmoid, 3-fold)
        from sklearn.calibration import CalibratedClassifierCV

        return make_pipeline(StandardScaler(), CalibratedClassifierCV(
            SVC(C=10.0, gamma="scale"), method="sigmoid", cv=3, ensemble=False))
    if name == "gradient_boosting":
        return HistGradientBoostingClassifier(max_iter=200, learning_rate=0.1,
                                              max_leaf_nodes=15, random_state=seed)
    if name == "mlp":
        return make_pipeline(StandardScaler(), MLPClassifier(hidden_layer_sizes=(64, 64),
                                                             alpha=1e-3, max_iter=2000,
                                                             random_state=seed))
    from taskcentric.errors import UnknownNameError

    raise UnknownNameError("classifier", name, CANDIDATES)


class LearnedClassifier:
    """A classifier of arm poses on :func:`pose_features` (angles, upper-arm and forearm
    directions); ``model`` is one of :data:`CANDIDATES`, or ``"auto"``: the best by
    ``cv``-fold cross-validated accuracy on the training set among ``candidates``
    (default :data:`CANDIDATES`; ties: their order). Single-class training data gives a
    constant classifier.

    Fitted state: ``model_`` (the chosen name), ``estimator_``, ``cv_scores_`` (name ->
    mean CV accuracy; empty when ``model`` was given), ``classes_``.
    """

    def __init__(self, model: str = "auto", cv: int = 5,
                 candidates: Sequence[str] | None = None, seed: int = 0) -> None:
        self.model = model
        self.cv = cv
        self.candidates = candidates
        self.seed = seed

    def get_params(self, deep: bool = True) -> dict:
        return {"model": self.model, "cv": self.cv, "candidates": self.candidates,
                "seed": self.seed}

    def set_params(self, **kw: Any) -> LearnedClassifier:
        for k, v in kw.items():
            setattr(self, k, v)
        return self

    def fit(self, q_deg: NDArray, y: NDArray) -> LearnedClassifier:
        from sklearn.model_selection import StratifiedKFold, cross_val_score

        X = pose_features(q_deg)
        y = np.asarray(y).astype(bool)
        self.classes_ = np.array([False, True])
        self.cv_scores_: dict[str, float] = {}
        if len(np.unique(y)) < 2:
            self.model_ = "constant"
            self.estimator_ = None
            self.constant_ = bool(y[0]) if len(y) else False
            return self
        name = self.model
        n_min = int(min(y.sum(), (~y).sum()))
        if name == "auto":
            folds = min(self.cv, n_min)
            if folds >= 2:
                skf = StratifiedKFold(folds, shuffle=True, random_state=self.seed)
                for c in (self.candidates or CANDIDATES):
                    if c == "svc_rbf" and n_min < 8:
                        continue  # its Platt scaling needs a few of each class per fold
                    sc = cross_val_score(_make_estimator(c, self.seed), X, y, cv=skf,
                                         error_score=np.nan)
                    if np.isfinite(sc).all():
                        self.cv_scores_[c] = float(sc.mean())
                name = (max(self.cv_scores_, key=lambda c: self.cv_scores_[c])
                        if self.cv_scores_ else "gradient_boosting")
            else:
                name = (self.candidates or CANDIDATES)[0]
        if name == "svc_rbf" and n_min < 6:  # Platt scaling needs a few of each class
            name = "gradient_boosting"
        self.model_ = name
        self.estimator_ = _make_estimator(name, self.seed).fit(X, y)
        return self

    def predict_proba(self, q_deg: NDArray) -> NDArray[np.float64]:
        q = np.atleast_2d(np.asarray(q_deg, float))
        if self.estimator_ is None:
            p = np.full(len(q), 1.0 if self.constant_ else 0.0)
        else:
            est = self.estimator_
            cls = list(est.classes_)
            p = est.predict_proba(pose_features(q))[:, cls.index(True)]
        return np.column_stack([1 - p, p])

    def predict(self, q_deg: NDArray) -> NDArray[np.bool_]:
        q = np.atleast_2d(np.asarray(q_deg, float))
        if self.estimator_ is None:
            return np.full(len(q), self.constant_)
        return self.predict_proba(q)[:, 1] >= 0.5

    def score(self, q_deg: NDArray, y: NDArray) -> float:
        return float((self.predict(q_deg) == np.asarray(y).astype(bool)).mean())


class MLPWeights:
    """A fitted ``StandardScaler`` + ``MLPClassifier`` (ReLU hidden layers, logistic
    output) as plain arrays: the shipped data's learned heads load from these in
    milliseconds instead of refitting (25 s per head), without pickle."""

    classes_ = np.array([False, True])

    def __init__(self, mean: NDArray, scale: NDArray, coefs: Sequence[NDArray],
                 intercepts: Sequence[NDArray]) -> None:
        self.mean = np.asarray(mean, float)
        self.scale = np.asarray(scale, float)
        self.coefs = [np.asarray(c, float) for c in coefs]
        self.intercepts = [np.asarray(b, float) for b in intercepts]

    @classmethod
    def from_estimator(cls, est) -> MLPWeights:
        """From a fitted ``make_pipeline(StandardScaler(), MLPClassifier(...))``."""
        scaler, mlp = est[0], est[-1]
        if mlp.activation != "relu" or mlp.out_activation_ != "logistic":
            raise ValueError("only ReLU MLPs with a logistic output are exported")
        if list(mlp.classes_) != [False, True]:
            raise ValueError("classes must be [False, True]")
        return cls(scaler.mean_, scaler.scale_, mlp.coefs_, mlp.intercepts_)

    def as_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "scale": self.scale.tolist(),
                "coefs": [c.tolist() for c in self.coefs],
                "intercepts": [b.tolist() for b in self.intercepts]}

    @classmethod
    def from_dict(cls, d: Mapping) -> MLPWeights:
        return cls(d["mean"], d["scale"], d["coefs"], d["intercepts"])

    def predict_proba(self, X: NDArray) -> NDArray[np.float64]:
        z = (np.asarray(X, float) - self.mean) / self.scale
        for W, b in zip(self.coefs[:-1], self.intercepts[:-1], strict=True):
            z = np.maximum(z @ W + b, 0.0)
        logit = (z @ self.coefs[-1] + self.intercepts[-1])[:, 0]
        p = 1.0 / (1.0 + np.exp(-np.clip(logit, -500, 500)))
        return np.column_stack([1 - p, p])


def training_digest(q: NDArray, y: NDArray) -> str:
    """SHA-256 of training poses and labels (rounded as the CSV stores them): stored
    weights are used only for the rows they were fitted on."""
    import hashlib

    h = hashlib.sha256(np.round(np.asarray(q, float), 3).tobytes())
    h.update(np.asarray(y, bool).tobytes())
    return h.hexdigest()


def from_weights(d: Mapping, seed: int = 0) -> LearnedClassifier:
    """A fitted :class:`LearnedClassifier` (model ``mlp``) from stored weights."""
    c = LearnedClassifier(model="mlp", seed=seed)
    c.classes_ = np.array([False, True])
    c.cv_scores_ = {}
    c.model_ = "mlp"
    c.estimator_ = MLPWeights.from_dict(d)
    return c


RULES: tuple[str, ...] = ("learned", "radius", "radius_strict")
"""The feasibility rules: the learned classifier; the 7.5 deg radius rule as the original
ran it (no labelled neighbour: feasible); our stricter reading (no neighbour: infeasible)."""


def make_rule(rule: str, model: str = "auto", seed: int = 0):
    """A fresh classifier for ``rule`` (one of :data:`RULES`)."""
    if rule == "radius":
        return RadiusRule()
    if rule == "radius_strict":
        return RadiusRule(no_neighbour="infeasible")
    if rule == "learned":
        return LearnedClassifier(model=model, seed=seed)
    from taskcentric.errors import UnknownNameError

    raise UnknownNameError("feasibility rule", rule, RULES)


def cv_accuracy(rule: str, q: NDArray, y: NDArray, model: str, folds: int = 5,
                seed: int = 0) -> dict[str, float] | None:
    """``folds``-fold CV accuracy and balanced accuracy of ``rule`` on (q, y)."""
    from sklearn.metrics import balanced_accuracy_score
    from sklearn.model_selection import StratifiedKFold

    y = np.asarray(y).astype(bool)
    k = min(folds, int(min(y.sum(), (~y).sum())))
    if k < 2:
        return None
    accs, bals = [], []
    for tr, te in StratifiedKFold(k, shuffle=True, random_state=seed).split(q, y):
        c = make_rule(rule, model, seed).fit(q[tr], y[tr])
        pred = c.predict(q[te])
        accs.append(float((pred == y[te]).mean()))
        bals.append(float(balanced_accuracy_score(y[te], pred)))
    return {"accuracy": float(np.mean(accs)), "balanced_accuracy": float(np.mean(bals)),
            "folds": k}


# ---------------------------------------------------------------------- the model
@dataclass(frozen=True)
class LabelledSet:
    """Labelled poses of one split: angles (n, 4) [deg] and the two heads' labels."""

    q: NDArray[np.float64]
    forearm: NDArray[np.bool_]
    whole: NDArray[np.bool_]

    def labels(self, head: str) -> NDArray[np.bool_]:
        return self.forearm if head == "forearm" else self.whole


class FeasibilityModel:
    """Answers "can the policy do ``subtask`` at this arm pose?" for poses (n, 4) [deg]
    of either arm (same angles), vectorised. Built by :func:`load_feasibility`."""

    def __init__(self, train: LabelledSet, rule: str = "learned",
                 models: Mapping[str, str] | None = None, meta: Mapping | None = None,
                 participant: str = PARTICIPANT, seed: int = 0) -> None:
        self.rule = rule
        self.train = train
        self.participant = participant
        self.seed = int(seed)
        self.meta = dict(meta or {})
        models = dict(models or {})
        weights = self.meta.get("weights", {}) if rule == "learned" else {}
        self.heads = {}
        for h in HEADS:
            w = weights.get(h)
            if (w is not None and models.get(h) == "mlp"
                    and w.get("training_digest") == training_digest(train.q, train.labels(h))):
                self.heads[h] = from_weights(w, seed)
            else:
                self.heads[h] = make_rule(rule, models.get(h, "auto"), seed).fit(
                    train.q, train.labels(h))

    def _head(self, subtask: str):
        if subtask not in SUBTASK_HEAD:
            from taskcentric.errors import UnknownNameError

            raise UnknownNameError("subtask", str(subtask), tuple(SUBTASK_HEAD))
        return self.heads[SUBTASK_HEAD[subtask]]

    def probability(self, subtask: str, q_deg: NDArray) -> NDArray[np.float64]:
        """The head's probability of success (n,); 0 outside the domain."""
        head = self._head(subtask)
        q = np.atleast_2d(np.asarray(q_deg, float))
        ok = in_domain(q, self.participant)
        p = np.zeros(len(q))
        if ok.any():
            p[ok] = head.predict_proba(q[ok])[:, 1]
        return p

    def feasible(self, subtask: str, q_deg: NDArray) -> NDArray[np.bool_]:
        """True where the pose is in the domain and the head predicts success (n,)."""
        head = self._head(subtask)
        q = np.atleast_2d(np.asarray(q_deg, float))
        ok = in_domain(q, self.participant)
        out = np.zeros(len(q), bool)
        if ok.any():
            out[ok] = head.predict(q[ok])
        return out

    def digest(self) -> str:
        """SHA-256 (:func:`taskcentric.digest.digest`) of what decides the answers: the
        rule, the participant, the seed, the training poses and labels, the classifiers
        the campaign chose and their stored weights (a plan records it, so that what it
        was planned with is known)."""
        from taskcentric.digest import digest

        if getattr(self, "_digest", None) is None:
            self._digest = digest({
                "rule": self.rule, "participant": self.participant, "seed": self.seed,
                "train": {"q": self.train.q, "forearm": self.train.forearm,
                          "whole": self.train.whole},
                "models": self.meta.get("models", {}) if self.rule == "learned" else {},
                "weights": self.meta.get("weights", {}) if self.rule == "learned" else {}})
        return self._digest

    def _campaign_figures(self) -> Mapping:
        """The campaign's figures of this rule (the JSON beside the CSV), ``{}`` when it
        measured none: a campaign file's ``radius`` figures are of the reading its
        ``domain.radius_rule_no_neighbour`` names (files before issue 22: ``infeasible``)."""
        rules = self.meta.get("rules", {})
        if self.rule == "learned":
            return rules.get("learned", {})
        measured = self.meta.get("domain", {}).get("radius_rule_no_neighbour", "infeasible")
        want = "infeasible" if self.rule == "radius_strict" else "feasible"
        return rules.get("radius", {}) if measured == want else {}

    def summary(self) -> dict:
        """Simulations, the rule, the classifiers and the campaign's held-out accuracy."""
        names = {h: (getattr(c, "model_", "radius_7.5deg") if self.rule == "learned"
                     else f"radius_{RADIUS_DEG:g}deg" + ("_strict" if self.rule == "radius_strict"
                                                         else "")) for h, c in self.heads.items()}
        acc = self._campaign_figures()
        return {"rule": self.rule, "participant": self.participant, "side": SIDE,
                "simulations": self.meta.get("simulations"),
                "training_poses": int(len(self.train.q)),
                "classifier": names,
                "accuracy": {h: acc.get(h, {}).get("test_accuracy") for h in HEADS},
                "subtask_heads": dict(SUBTASK_HEAD),
                "domain": {"bounds_deg": {n: list(DOF_BOUNDS_DEG[n]) for n in DOF_NAMES},
                           "forearm_elevation_limit_deg": FOREARM_ELEVATION_LIMIT_DEG,
                           "self_collision": "excluded"}}


class MarginFeasibility:
    """A pose is feasible only if it and its neighbours ``margin_deg`` away along each of
    the four angles (both ways) are: the learned counterpart of the original's 7.5 deg
    radius rule ("every labelled neighbour within 7.5 deg is good"), and the margin a
    plan needs when the person's arm drifts by a few degrees while the robot pulls.
    ``probability`` is the lowest of the nine."""

    def __init__(self, base: FeasibilityModel, margin_deg: float = 5.0) -> None:
        self.base = base
        self.margin_deg = float(margin_deg)
        self.offsets = np.vstack([np.zeros(4), *(s * self.margin_deg * np.eye(4)[i]
                                                 for i in range(4) for s in (1.0, -1.0))])

    def _each(self, fn, subtask: str, q_deg: NDArray) -> NDArray:
        q = np.atleast_2d(np.asarray(q_deg, float))
        shifted = (q[None, :, :] + self.offsets[:, None, :]).reshape(-1, 4)
        return fn(subtask, shifted).reshape(len(self.offsets), len(q))

    def feasible(self, subtask: str, q_deg: NDArray) -> NDArray[np.bool_]:
        return self._each(self.base.feasible, subtask, q_deg).all(axis=0)

    def probability(self, subtask: str, q_deg: NDArray) -> NDArray[np.float64]:
        return self._each(self.base.probability, subtask, q_deg).min(axis=0)

    def digest(self) -> str:
        """The base model's :meth:`FeasibilityModel.digest` with the margin."""
        from taskcentric.digest import digest

        return digest({"base": self.base.digest(), "margin_deg": self.margin_deg})

    def summary(self) -> dict:
        return {**self.base.summary(), "margin_deg": self.margin_deg}


# ---------------------------------------------------------------------- shipped data
CSV_COLUMNS = ("shoulder_x", "shoulder_y", "shoulder_z", "elbow", "forearm_ok", "whole_ok",
               "outcome", "reason", "split", "variant")


def read_labels(path: Path) -> list[dict]:
    """The shipped CSV's rows (angles as floats, labels as bools)."""
    from taskcentric.errors import ModelFileError

    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
        for r in rows:
            for n in DOF_NAMES:
                r[n] = float(r[n])
            r["forearm_ok"] = r["forearm_ok"] in ("1", "True", "true")
            r["whole_ok"] = r["whole_ok"] in ("1", "True", "true")
    except (OSError, KeyError, ValueError) as e:
        raise ModelFileError(str(path), f"not a feasibility label file ({e})") from None
    return rows


HELD_OUT_SPLITS = ("test", "test2")
"""The shipped CSV's held-out splits: the campaign's first set and its second."""


def labelled_set(rows: Sequence[Mapping], split: str | Sequence[str]) -> LabelledSet:
    """The labelling run's rows of ``split`` (a name, or several pooled)."""
    want = (split,) if isinstance(split, str) else tuple(split)
    sel = [r for r in rows if r["split"] in want and r.get("variant", "label") == "label"]
    q = np.array([[r[n] for n in DOF_NAMES] for r in sel], float).reshape(-1, 4)
    return LabelledSet(q, np.array([bool(r["forearm_ok"]) for r in sel], bool),
                       np.array([bool(r["whole_ok"]) for r in sel], bool))


def shipped_path() -> Path:
    from importlib import resources

    return Path(str(resources.files("taskcentric").joinpath("data", "dressing", DATA_CSV)))


def load_feasibility(path: str | Path | None = None,
                     rule: Literal["learned", "radius", "radius_strict"] = "learned"
                     ) -> FeasibilityModel:
    """The feasibility model refitted from a label CSV (``None``: the shipped data of
    ``male_50th``), on its ``train`` rows, with the classifier the campaign chose
    (read from the JSON beside the CSV; cross-validation otherwise)."""
    from taskcentric.errors import ModelFileError, UnknownNameError

    if rule not in RULES:
        raise UnknownNameError("feasibility rule", str(rule), RULES)
    p = Path(path) if path is not None else shipped_path()
    if not p.is_file():
        raise ModelFileError(str(p), "no such feasibility label file")
    mp = p.with_suffix(".json")
    stamp = (str(p.resolve()), rule, p.stat().st_mtime_ns,
             mp.stat().st_mtime_ns if mp.is_file() else 0)
    if stamp in _LOADED:  # refitting takes seconds; a process loads each file once
        return _LOADED[stamp]
    rows = read_labels(p)
    train = labelled_set(rows, "train")
    if len(train.q) == 0:
        raise ModelFileError(str(p), "no training rows (split=train, variant=label)")
    meta: dict = {}
    if mp.is_file():
        try:
            meta = json.loads(mp.read_text())
        except (OSError, ValueError):
            meta = {}
    models = meta.get("models", {}) if rule == "learned" else {}
    model = FeasibilityModel(train, rule, models=models, meta=meta,
                             participant=meta.get("participant", PARTICIPANT))
    _LOADED[stamp] = model
    return model


_LOADED: dict[tuple, FeasibilityModel] = {}
