"""Where the person's head is, from the pressure mat.

Two estimators behind one interface (:class:`HeadEstimator`):

* :class:`CenterOfPressureEstimator`, the dissertation's (§3.3.1; the final
  launch's ``body_center_tf_broadcaster.py``, original_system.md §8): the head
  lies on the line of the image's lateral centre of pressure, at a fixed
  0.25 m from the mat's top edge; a 30-sample median smooths it.
* :class:`BodyFitEstimator`, ours: the person's body model (stature, mass and
  sex, as the system knows them) is laid on a simulated mat once, giving a
  template of the load it presses into the mattress; each image is fitted by
  that template moved by ``(x, y, yaw)`` (Gauss-Newton on the squared
  difference, started from the image's centre of pressure and principal axis);
  the head, which the fitted template places to a few centimetres, is then
  refined on its own load (the head presses a blob of its own, separated from
  the shoulders by the neck, which does not touch the mattress): the centre
  of pressure within 11 cm of the predicted head, corrected by the same
  measurement made on the fitted template. Its height comes from the mat
  surface and the model's head-centre height above it. ``design`` selects
  the variants measured alongside: ``moments`` (centre of pressure and
  principal axis placing the model, no fit), ``moments_head`` (those, then the
  head refinement) and ``fit`` (the whole-body fit without the refinement).
  No median by default: the head moves between images and a median lags it
  (measured in benchmarks/bench_head_estimation.py).

Every estimate is in the bed frame (x along the bed from the head end, y to the
supine person's left, z up) [m], with the mat coordinates ``(u, v)`` it came from.
``update(image)`` streams (each estimator's median window), ``estimate()``
returns the current streamed estimate, ``estimate(image)`` one image's and
``estimate(images)`` the median over a batch.

:func:`head_estimation_table` runs the §3.4 evaluation on simulated people.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Literal, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import binary_dilation, gaussian_filter, uniform_filter

from taskcentric.bedside import devices
from taskcentric.bedside.pressure import (
    BedPose,
    MatGeometry,
    Mattress,
    PersonOnBed,
    PoseVariation,
    SensorModel,
    SimulatedPressureMat,
    geometry_of,
    is_occupied,
    load_image,
)
from taskcentric.errors import InvalidInputError, UnknownNameError
from taskcentric.models import human
from taskcentric.models.furniture import BedSpec

FloatArray = NDArray[np.float64]
HEAD_FROM_TOP_M = 0.25
"""The dissertation's assumed head position along the mat, from its top edge [m]."""
MEDIAN_WINDOW = 30
"""The original's circular buffer of head estimates (original_system.md §8)."""


class HeadEstimate(NamedTuple):
    """A head position. ``x, y, z`` [m] in the bed frame (``est[0], est[1]`` is the
    horizontal position); ``u, v`` [m] on the mat; ``yaw`` [rad] the body's heading
    on the bed when estimated (NaN otherwise); ``estimator`` its name."""

    x: float
    y: float
    z: float
    u: float
    v: float
    yaw: float = math.nan
    estimator: str = ""


@runtime_checkable
class HeadEstimator(Protocol):
    """Head position from pressure images."""

    name: str

    def reset(self) -> None:
        """Forget the images streamed so far."""

    def update(self, image: devices.PressureImage) -> HeadEstimate | None:
        """Stream one image; the current (filtered) estimate, None while there is none."""

    def estimate(
        self, images: devices.PressureImage | Sequence[devices.PressureImage] | None = None
    ) -> HeadEstimate | None:
        """The streamed estimate (no argument), one image's, or a batch's median."""


class _Streamed:
    """The shared streaming part: a median over the last ``window`` single-image
    estimates (images with nobody on the bed are skipped)."""

    name = ""

    def __init__(self, window: int, threshold_kg: float) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise InvalidInputError("window", window, "an integer >= 1")
        self.window = window
        self.threshold_kg = threshold_kg
        self._buffer: deque[HeadEstimate] = deque(maxlen=window)

    def single(self, image: devices.PressureImage) -> HeadEstimate | None:
        raise NotImplementedError

    def _single(self, image: devices.PressureImage) -> HeadEstimate | None:
        if not is_occupied(image, self.threshold_kg):
            return None
        return self.single(image)

    def reset(self) -> None:
        self._buffer.clear()

    def update(self, image: devices.PressureImage) -> HeadEstimate | None:
        est = self._single(image)
        if est is not None:
            self._buffer.append(est)
        return self.estimate()

    def estimate(self, images=None) -> HeadEstimate | None:
        if images is None:
            return _median(list(self._buffer), self.name)
        if isinstance(images, devices.PressureImage):
            return self._single(images)
        return _median([e for e in map(self._single, images) if e is not None], self.name)


def _median(estimates: list[HeadEstimate], name: str) -> HeadEstimate | None:
    """Component-wise median (the original sorted its buffer by y and took the
    middle sample; for the lateral coordinate it is the same number)."""
    if not estimates:
        return None
    if len(estimates) == 1:
        return estimates[0]
    a = np.array([e[:6] for e in estimates], dtype=float)
    with np.errstate(all="ignore"):
        m = np.nanmedian(a, axis=0) if np.isfinite(a[:, 5]).any() else np.median(a, axis=0)
    return HeadEstimate(*(float(x) for x in m), estimator=name)


# ---------------------------------------------------------------------------
# the dissertation's estimator


class CenterOfPressureEstimator(_Streamed):
    """The dissertation's estimator (§3.3.1): lateral centre of pressure, head at a
    fixed distance from the mat's top, 30-sample median.

    Args:
        head_from_top_m: the head's assumed distance from the mat's top edge, along
            the mat [m] (dissertation: ~25 cm; the original code: row 10 of the
            x2-upsampled image).
        window: median window [images].
        head_height_m: the head centre's assumed height above the mat [m], for the
            3-D estimate (the 50th-percentile male model's 0.085 m).
        threshold_kg: images below this load are not used (the occupancy threshold).
    """

    name = "cop"

    def __init__(self, head_from_top_m: float = HEAD_FROM_TOP_M, window: int = MEDIAN_WINDOW,
                 head_height_m: float = 0.085, threshold_kg: float = 20.0) -> None:
        super().__init__(window, threshold_kg)
        self.head_from_top_m = head_from_top_m
        self.head_height_m = head_height_m

    def single(self, image: devices.PressureImage) -> HeadEstimate | None:
        g = geometry_of(image)
        p = np.asarray(image.taxels, dtype=float)
        total = p.sum()
        if total <= 0:
            return None
        v = float(p.sum(axis=0) @ g.v_centers() / total)
        u = self.head_from_top_m
        x, y, z = g.uv_to_bed(u, v, self.head_height_m)
        return HeadEstimate(float(x), float(y), float(z), u, v, math.nan, self.name)


# ---------------------------------------------------------------------------
# ours: fit the body model's load


Design = Literal["moments", "moments_head", "fit", "fit_head"]
DESIGNS: tuple[str, ...] = ("moments", "moments_head", "fit", "fit_head")


@dataclass(frozen=True, eq=False)
class _Template:
    """The model's expected (noiseless, blurred) taxel reading as a field over the mat:
    ``T[i, j]`` is what a taxel centred at fine cell ``(i, j)`` would read [kPa]."""

    T: FloatArray  # (3, H, W): value, d/du, d/dv
    u0: float  # u of fine row 0 [m]
    v0: float
    step: float  # fine cell size [m]
    total: float  # summed reading of the mat's taxels [kPa]
    cop: tuple[float, float]  # its centre of pressure (u, v) [m]
    angle: float  # its principal axis, from the u axis [rad]
    head: tuple[float, float]  # the head centre (u, v) [m]
    head_height: float  # above the mat along its normal [m]
    head_local: tuple[float, float]  # the local centre of pressure around the head [m]


def _principal_angle(p: FloatArray, u: FloatArray, v: FloatArray) -> tuple[float, float, float]:
    """Centre ``(u, v)`` and major-axis angle from the u axis [rad] of a load image."""
    total = p.sum()
    su = p.sum(axis=1)
    sv = p.sum(axis=0)
    cu = float(su @ u / total)
    cv = float(sv @ v / total)
    du, dv = u - cu, v - cv
    cuu = float(su @ du**2 / total)
    cvv = float(sv @ dv**2 / total)
    cuv = float(du @ p @ dv / total)
    return cu, cv, 0.5 * math.atan2(2 * cuv, cuu - cvv)


class BodyFitEstimator(_Streamed):
    """Ours: fit the body model's load to the image (x, y, yaw), then the head's own load.

    Args:
        person: the body model: a profile, or stature [m], mass [kg] and sex as the
            system knows them (``(stature, mass, sex)``; a model scaled from the
            50th-percentile body, :func:`taskcentric.models.human.scaled_body`).
        design: ``fit_head`` (default), ``fit`` or ``moments`` (see the module docstring).
        window: median window [images] (1: every image on its own).
        head_window_m: radius of the head refinement's window [m].
        iterations: Gauss-Newton iterations of the fit (4: Cauchy weights or 6
            iterations changed the mean yaw error by < 0.05 deg on the study).
        blur_sigma: the sensor blur the template assumes [taxels].
        threshold_kg: images below this load are not used.
    """

    def __init__(self, person: human.PersonProfile | tuple[float, float, str],
                 design: Design = "fit_head", *, window: int = 1, head_window_m: float = 0.11,
                 iterations: int = 4, blur_sigma: float = 0.35,
                 threshold_kg: float = 20.0) -> None:
        super().__init__(window, threshold_kg)
        if design not in DESIGNS:
            raise InvalidInputError("design", design, choices=DESIGNS)
        if not isinstance(person, human.PersonProfile):
            stature, mass, sex = person
            person = human.PersonProfile(f"model_{stature:.2f}m_{mass:.0f}kg", sex,
                                         human.scaled_body(stature, mass, sex))
        self.person = person
        self.design = design
        self.name = "body_fit" if design == "fit_head" else f"body_fit_{design}"
        self.head_window_m = head_window_m
        self.iterations = iterations
        self.blur_sigma = blur_sigma
        self._model = PersonOnBed(person)
        self._templates: dict[tuple, _Template] = {}

    # ------------------------------------------------------------------ template
    def template(self, geometry: MatGeometry) -> _Template:
        """The template for a mat (built once per head-rest angle, to 0.5 deg)."""
        key = (round(math.degrees(geometry.head_rest) * 2) / 2, geometry.rows, geometry.cols,
               geometry.pitch)
        if key not in self._templates:
            self._templates[key] = self._build(replace(geometry, head_rest=math.radians(
                key[0])))
        return self._templates[key]

    def _build(self, g: MatGeometry, f: int = 3) -> _Template:
        # the body on a flat-fine grid: cells of pitch / f; the pressure field, averaged
        # over a taxel (box of f cells) and blurred as the sensor does
        bed = BedSpec()
        fine = replace(g, rows=g.rows * f, cols=g.cols * f, pitch=g.pitch / f)
        body = self._model.pose(BedPose(), 0.0, g.head_rest)
        load = load_image(body, fine, Mattress(supersample=1), bed)
        P = uniform_filter(load.taxels_kpa, size=f, mode="constant")
        if self.blur_sigma > 0:
            P = gaussian_filter(P, self.blur_sigma * f, mode="constant", truncate=2.0)
        step = fine.pitch
        Tu, Tv = np.gradient(P, step)
        u = fine.u_centers()
        v = fine.v_centers()
        # its reading on the real taxels: the cells at the taxel centres
        centres = P[f // 2::f, f // 2::f]
        cu, cv, angle = _principal_angle(centres, g.u_centers(), g.v_centers())
        hu, hv, hh = g.bed_to_uv(body.head)
        tmpl = _Template(np.stack([P, Tu, Tv]), float(u[0]), float(v[0]), step,
                         float(centres.sum()), (cu, cv), angle, (float(hu), float(hv)),
                         float(hh), (math.nan, math.nan))
        local = self._local_cop(centres, g, (float(hu), float(hv)))
        return replace(tmpl, head_local=local)

    def _sample(self, t: _Template, qu: FloatArray, qv: FloatArray) -> FloatArray:
        """Bilinear samples ``(3, n)`` of the template at template points [m]."""
        H, W = t.T.shape[1:]
        fi = (qu - t.u0) / t.step
        fj = (qv - t.v0) / t.step
        i0 = np.floor(fi).astype(int)
        j0 = np.floor(fj).astype(int)
        a = fi - i0
        b = fj - j0
        inside = (i0 >= 0) & (i0 < H - 1) & (j0 >= 0) & (j0 < W - 1)
        i0 = np.clip(i0, 0, H - 2)
        j0 = np.clip(j0, 0, W - 2)
        T = t.T
        out = (T[:, i0, j0] * ((1 - a) * (1 - b)) + T[:, i0 + 1, j0] * (a * (1 - b))
               + T[:, i0, j0 + 1] * ((1 - a) * b) + T[:, i0 + 1, j0 + 1] * (a * b))
        return np.where(inside, out, 0.0)

    # ------------------------------------------------------------------ estimate
    def single(self, image: devices.PressureImage) -> HeadEstimate | None:
        g = geometry_of(image)
        p = np.asarray(image.taxels, dtype=float)
        if p.sum() <= 0:
            return None
        t = self.template(g)
        u, v = g.u_centers(), g.v_centers()
        cu, cv, angle = _principal_angle(p, u, v)
        # the body's heading: the image's principal axis less the template's, folded
        # into +-45 deg (the axis has no sign; a person lies along the bed)
        phi = (angle - t.angle + math.pi / 2) % math.pi - math.pi / 2
        phi = min(max(phi, -math.pi / 4), math.pi / 4)
        c = np.array([cu, cv])
        if self.design.startswith("fit"):
            c, phi = self._fit(p, g, t, c, phi)
        R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
        head = c + R @ (np.array(t.head) - np.array(t.cop))
        if self.design.endswith("_head"):
            local = self._local_cop(p, g, tuple(head))
            if np.all(np.isfinite(local)):
                # the same measurement on the template: its offset from the head centre
                offset = np.array(t.head) - np.array(t.head_local)
                head = np.array(local) + R @ offset
        x, y, z = g.uv_to_bed(head[0], head[1], t.head_height)
        return HeadEstimate(float(x), float(y), float(z), float(head[0]), float(head[1]),
                            float(phi), self.name)

    def _fit(self, p: FloatArray, g: MatGeometry, t: _Template, c: FloatArray,
             phi: float) -> tuple[FloatArray, float]:
        """Gauss-Newton on sum (image - s T(R^T (x - c) + cop_T))^2 over (c, phi)."""
        # taxels near the load (a fitted template's load lies within 3 taxels of it)
        near = binary_dilation(p > 0, iterations=3)
        uu, vv = np.meshgrid(g.u_centers(), g.v_centers(), indexing="ij")
        X = np.stack([uu[near], vv[near]])
        y = p[near]
        s = y.sum() / t.total
        c = np.asarray(c, dtype=float).copy()
        cop = np.array(t.cop)[:, None]
        for _ in range(self.iterations):
            co, si = math.cos(phi), math.sin(phi)
            Rt = np.array([[co, si], [-si, co]])
            dRt = np.array([[-si, co], [-co, -si]])
            d = X - c[:, None]
            q = Rt @ d + cop
            T, Tu, Tv = self._sample(t, q[0], q[1])
            r = y - s * T
            grad = np.stack([Tu, Tv])  # d T / d q
            dq_dphi = dRt @ d
            J = s * np.stack([-(grad * Rt[:, 0:1]).sum(0), -(grad * Rt[:, 1:2]).sum(0),
                              (grad * dq_dphi).sum(0)], axis=1)
            A = J.T @ J
            if not np.all(np.isfinite(A)) or np.linalg.det(A) <= 0:
                break
            step = np.linalg.solve(A + 1e-9 * np.trace(A) * np.eye(3), J.T @ r)
            c = c + step[:2]
            phi = float(phi + step[2])
            if abs(step[0]) + abs(step[1]) < 1e-4 and abs(step[2]) < 1e-4:
                break
        return c, phi

    def _local_cop(self, p: FloatArray, g: MatGeometry,
                   centre: tuple[float, float]) -> tuple[float, float]:
        """Centre of pressure of the taxels within ``head_window_m`` of ``centre``,
        re-centred twice (mean shift)."""
        u, v = g.u_centers(), g.v_centers()
        cu, cv = centre
        r2 = self.head_window_m**2
        for _ in range(3):
            w = p * (((u[:, None] - cu) ** 2 + (v[None, :] - cv) ** 2) <= r2)
            tot = w.sum()
            if tot <= 0:
                return math.nan, math.nan
            cu = float(w.sum(axis=1) @ u / tot)
            cv = float(w.sum(axis=0) @ v / tot)
        return cu, cv


def default_estimator(person: human.PersonProfile | None = None) -> HeadEstimator:
    """The bedside system's estimator: ours for a known person, else the dissertation's."""
    return CenterOfPressureEstimator() if person is None else BodyFitEstimator(person)


ESTIMATORS: dict[str, Callable[[human.PersonProfile], HeadEstimator]] = {
    "cop": lambda person: CenterOfPressureEstimator(),
    "body_fit": lambda person: BodyFitEstimator(person, "fit_head"),
    "body_fit_fit": lambda person: BodyFitEstimator(person, "fit"),
    "body_fit_moments": lambda person: BodyFitEstimator(person, "moments"),
    "body_fit_moments_head": lambda person: BodyFitEstimator(person, "moments_head"),
    "body_fit_median5": lambda person: BodyFitEstimator(person, "fit_head", window=5),
}
"""Estimator names -> factories given the body model the system has of the person."""


# ---------------------------------------------------------------------------
# the §3.4 evaluation on simulated people

STUDY_PEOPLE: tuple[tuple[str, str, float, float], ...] = (
    ("f1", "female", 1.60, 52.0),
    ("f2", "female", 1.63, 68.0),
    ("f3", "female", 1.68, 58.0),
    ("f4", "female", 1.72, 75.0),
    ("m1", "male", 1.70, 62.0),
    ("m2", "male", 1.76, 80.0),
    ("m3", "male", 1.81, 72.0),
    ("m4", "male", 1.87, 95.0),
)
"""The 8 synthetic people ``(name, sex, stature [m], mass [kg])``: the §3.4 study's
range (52-95 kg, 1.60-1.87 m) with its extremes, four of each sex, statures and
masses interleaved so that build (BMI 20-27) varies independently of size."""

_VARIATION = PoseVariation()
_SENSOR = SensorModel()
INDIVIDUAL_SIGMA = 0.03
"""Relative spread of each segment dimension about the scaled body (individuals differ
from the stature-and-mass model the estimator uses)."""


def study_people(seed: int = 2018) -> tuple[human.PersonProfile, ...]:
    """The 8 study people, each a scaled body with individual segment proportions (every
    length and girth times a factor drawn from N(1, 3 %), seeded by ``seed``)."""
    rng = np.random.default_rng(seed)
    out = []
    for name, sex, stature, mass in STUDY_PEOPLE:
        body = human.scaled_body(stature, mass, sex)
        fields = human.LENGTH_FIELDS + human.GIRTH_FIELDS
        factors = np.clip(rng.normal(1.0, INDIVIDUAL_SIGMA, len(fields)), 0.9, 1.1)
        values = {f: getattr(body, f) * k for f, k in zip(fields, factors)}
        values["lumbar_height"] = min(values["lumbar_height"], 0.9 * values["trunk_length"])
        body = human.body_with_overrides(body, **values)
        out.append(human.PersonProfile(f"{name}_{sex}_{stature:.2f}m_{mass:.0f}kg", sex, body))
    return tuple(out)


def known_model(person: human.PersonProfile) -> human.PersonProfile:
    """The body model the system has of ``person``: scaled from stature, mass and sex."""
    b = person.body
    return human.PersonProfile(f"model_of_{person.name}", person.sex,
                               human.scaled_body(b.stature, b.mass, person.sex))


@dataclass(frozen=True)
class HeadEstimationRow:
    """One person's (or, ``person == "all"``, every person's) errors with one estimator.

    Errors are absolute differences from the true head centre [cm]: ``y`` across the
    bed (the dissertation's measure), ``x`` along it, ``3d`` in space (the estimator's
    height included). ``ms_per_image`` is the mean time of one ``update`` [ms].
    """

    person: str
    estimator: str
    images: int
    error_y_mean_cm: float
    error_y_std_cm: float
    error_x_mean_cm: float
    ms_per_image: float
    error_x_std_cm: float
    error_3d_mean_cm: float
    error_3d_std_cm: float

    def as_dict(self) -> dict[str, float | int | str]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


COLUMNS: tuple[str, ...] = tuple(HeadEstimationRow.__dataclass_fields__)
"""The CSV columns of :class:`HeadEstimationRow`, in order."""


@dataclass(frozen=True, eq=False)
class HeadEstimationRun:
    """Per-image errors of a run: ``errors[(person, estimator)]`` ``(images, 5)``:
    signed x and y [m], 3-D distance [m], signed yaw [rad] (NaN when the estimator
    has none), and signed y from the forehead instead of the head centre [m] (the
    dissertation's ground truth was the forehead marker's projection onto the bed;
    it moves sideways when the head turns); ``seconds[(person, estimator)]``
    ``(images,)``: time of ``update``."""

    people: tuple[str, ...]
    estimators: tuple[str, ...]
    errors: Mapping[tuple[str, str], FloatArray]
    seconds: Mapping[tuple[str, str], FloatArray]
    settings: Mapping[str, object]

    def rows(self, pooled: bool = False) -> list[HeadEstimationRow]:
        """One row per person and estimator; with ``pooled`` also one per estimator
        over every person's images (``person = "all"``)."""
        out = [self._row(p, e, self.errors[p, e], self.seconds[p, e])
               for p in self.people for e in self.estimators]
        if pooled:
            for e in self.estimators:
                err = np.concatenate([self.errors[p, e] for p in self.people])
                sec = np.concatenate([self.seconds[p, e] for p in self.people])
                out.append(self._row("all", e, err, sec))
        return out

    @staticmethod
    def _row(person: str, est: str, err: FloatArray, sec: FloatArray) -> HeadEstimationRow:
        # images without an estimate (nobody detected) are left out of the errors
        err = err[np.isfinite(err[:, 0])]
        if len(err) == 0:
            err = np.full((1, 5), np.nan)
        ax, ay, a3 = np.abs(err[:, 0]) * 100, np.abs(err[:, 1]) * 100, err[:, 2] * 100
        return HeadEstimationRow(
            person, est, int(np.isfinite(err[:, 0]).sum()), float(ay.mean()),
            float(ay.std()), float(ax.mean()), float(sec.mean() * 1e3), float(ax.std()),
            float(a3.mean()), float(a3.std()))


def run_head_estimation(
    people: Iterable[human.PersonProfile] | None = None,
    images: int = 50,
    seed: int = 0,
    estimators: Sequence[str] = ("cop", "body_fit"),
    *,
    warmup: int = MEDIAN_WINDOW,
    variation: PoseVariation = _VARIATION,
    sensor: SensorModel = _SENSOR,
    models: Callable[[human.PersonProfile], human.PersonProfile] = known_model,
) -> HeadEstimationRun:
    """The §3.4 evaluation: each person lies down (a session pose, seeded), the mat
    streams ``warmup`` frames then ``images`` evaluated frames (5 Hz; the pose changes
    a little between frames); every estimator sees every frame through ``update``
    and is scored on the evaluated frames against the true head centre.

    Args:
        people: the people (default :func:`study_people`).
        images: evaluated frames per person.
        seed: seeds the session poses, the mats' gains and noise.
        estimators: names in :data:`ESTIMATORS`.
        warmup: frames streamed before the evaluation (the median windows fill).
        variation: the pose generator; sensor: the mat's errors.
        models: the body model each estimator gets for a person.
    """
    for e in estimators:
        if e not in ESTIMATORS:
            raise UnknownNameError("estimator", e, ESTIMATORS)
    if isinstance(images, bool) or not isinstance(images, int) or images < 1:
        raise InvalidInputError("images", images, "an integer >= 1")
    people = study_people() if people is None else tuple(people)
    errors: dict[tuple[str, str], FloatArray] = {}
    seconds: dict[tuple[str, str], FloatArray] = {}
    for k, person in enumerate(people):
        rng = np.random.default_rng([seed, k])
        pose = variation.session_pose(rng)
        mat = SimulatedPressureMat(person, pose=pose, variation=variation, sensor=sensor,
                                   seed=seed * 1000 + k)
        readings = mat.readings(warmup + images)
        model = models(person)
        for name in estimators:
            est = ESTIMATORS[name](model)
            est.reset()
            err = np.full((images, 5), np.nan)
            sec = np.zeros(images)
            for i, r in enumerate(readings):
                t0 = time.perf_counter()
                e = est.update(r.image)
                dt = time.perf_counter() - t0
                j = i - warmup
                if j < 0:
                    continue
                sec[j] = dt
                if e is not None:
                    h = r.truth.head
                    err[j] = (e.x - h[0], e.y - h[1], math.dist((e.x, e.y, e.z), tuple(h)),
                              e.yaw - r.truth.pose.yaw,
                              e.y - r.truth.body.frames["forehead"][1])
            errors[person.name, name] = err
            seconds[person.name, name] = sec
    settings = {"images": images, "seed": seed, "warmup": warmup,
                "estimators": list(estimators), "variation": variation.__dict__,
                "sensor": sensor.__dict__}
    return HeadEstimationRun(tuple(p.name for p in people), tuple(estimators), errors,
                             seconds, settings)


def head_estimation_table(
    people: Iterable[human.PersonProfile] | None = None,
    images: int = 50,
    seed: int = 0,
    estimators: Sequence[str] = ("cop", "body_fit"),
    *,
    pooled: bool = False,
    **kwargs,
) -> list[dict[str, float | int | str]]:
    """Rows of ``head_estimation.csv`` (:data:`COLUMNS`): one per person and estimator
    (and per estimator over everyone with ``pooled``). See :func:`run_head_estimation`."""
    run = run_head_estimation(people, images, seed, estimators, **kwargs)
    return [r.as_dict() for r in run.rows(pooled)]


__all__ = [
    "COLUMNS", "DESIGNS", "ESTIMATORS", "HEAD_FROM_TOP_M", "MEDIAN_WINDOW", "STUDY_PEOPLE",
    "BodyFitEstimator", "CenterOfPressureEstimator", "HeadEstimate", "HeadEstimationRow",
    "HeadEstimationRun", "HeadEstimator", "default_estimator", "head_estimation_table",
    "known_model", "run_head_estimation", "study_people",
]
