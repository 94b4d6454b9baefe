"""Head-position estimators on simulated pressure images, and the study table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taskcentric.bedside import devices
from taskcentric.bedside.estimation import (
    COLUMNS,
    DESIGNS,
    BodyFitEstimator,
    CenterOfPressureEstimator,
    HeadEstimate,
    HeadEstimator,
    default_estimator,
    head_estimation_table,
    known_model,
    run_head_estimation,
    study_people,
)
from taskcentric.bedside.figures import plot_pressure_image
from taskcentric.bedside.pressure import (
    STILL,
    BedPose,
    PersonOnBed,
    PoseVariation,
    SimulatedPressureMat,
    reading_of,
    skull_contact_offset,
)
from taskcentric.errors import InvalidInputError, UnknownNameError
from taskcentric.models import human

PEOPLE = study_people()
MALE = human.load_person("male_50th")
POSES = [
    BedPose(),
    BedPose(offset_x=0.04, offset_y=0.09, yaw=math.radians(5),
            shoulder_abduction=(math.radians(15), math.radians(5)), neck_rotation=0.3),
    BedPose(offset_y=-0.1, yaw=math.radians(-4), hip_abduction=(math.radians(10), 0.0)),
]  # fmt: skip


@pytest.fixture(scope="module")
def fits():
    """Our estimator for two study people (built on their stature-and-mass models)."""
    return {p.name: BodyFitEstimator(known_model(p)) for p in (PEOPLE[0], PEOPLE[6])}


@pytest.mark.parametrize("k", [0, 6])
@pytest.mark.parametrize("pose", POSES)
def test_ours_on_noiseless_images(fits, k, pose):
    person = PEOPLE[k]
    r = reading_of(person, pose)
    est = fits[person.name].estimate(r.image)
    h = r.truth.head
    # a turned head rests beside its centre (the skull is no sphere): the image shows
    # where it rests, so that is what the estimate finds
    rest_y = h[1] + skull_contact_offset(pose.neck_rotation)
    assert abs(est.y - rest_y) < 0.005
    assert abs(est.x - h[0]) < 0.005
    assert math.dist((est.x, est.y, est.z), h) < 0.02  # the model's head height: +-3 %
    assert est.yaw == pytest.approx(pose.yaw, abs=math.radians(1.5))
    assert est.estimator == "body_fit"


def test_skull_contact_offset():
    # straight up: under the centre; turned, away from the face, 1.8 cm at 30 deg
    assert skull_contact_offset(0.0) == 0.0
    assert skull_contact_offset(math.radians(30)) == pytest.approx(-0.018, abs=0.001)
    assert skull_contact_offset(math.radians(-30)) == -skull_contact_offset(math.radians(30))
    # the image follows it
    turned = reading_of(MALE, BedPose(neck_rotation=math.radians(30)), sensor=None)
    straight = reading_of(MALE, BedPose(), sensor=None)
    est = BodyFitEstimator(MALE, window=1)
    dy = est.estimate(turned.image).y - est.estimate(straight.image).y
    assert dy == pytest.approx(-0.018, abs=0.004)


def test_dissertation_estimator_on_noiseless_images():
    est = CenterOfPressureEstimator()
    # a straight, symmetric person: the lateral CoP is the head's line
    for dy in (-0.1, 0.0, 0.07):
        r = reading_of(MALE, BedPose(offset_y=dy))
        e = est.estimate(r.image)
        assert e.y == pytest.approx(r.truth.head[1], abs=1e-3)
        assert e.u == 0.25 and e.x == pytest.approx(r.image.geometry.top_x + 0.25)
        assert e.z == pytest.approx(r.image.geometry.surface_z + 0.085)
        assert math.isnan(e.yaw)
    # a skewed person: the head is off the body's centre line by the skew
    r = reading_of(MALE, BedPose(yaw=math.radians(5)))
    e = est.estimate(r.image)
    lever = r.truth.center_of_mass[0] - r.truth.head[0]
    assert e.y - r.truth.head[1] == pytest.approx(lever * math.tan(math.radians(5)), abs=0.01)


def test_every_design_is_close_on_a_plain_image():
    r = reading_of(MALE, BedPose(offset_y=0.05, yaw=math.radians(3)))
    h = r.truth.head
    for design in DESIGNS:
        e = BodyFitEstimator(MALE, design).estimate(r.image)
        assert abs(e.y - h[1]) < 0.02 and abs(e.x - h[0]) < 0.03, design
        assert e.estimator.startswith("body_fit")


def test_streaming_median_and_batches():
    mat = SimulatedPressureMat(MALE, seed=9)
    images = [mat.read(k / 5) for k in range(7)]
    est = CenterOfPressureEstimator(window=4)
    assert est.estimate() is None
    singles = [est.estimate(im) for im in images]
    for k, im in enumerate(images):
        out = est.update(im)
        recent = [s.y for s in singles[max(0, k - 3):k + 1]]
        assert out.y == pytest.approx(float(np.median(recent)))
    assert est.estimate().y == pytest.approx(out.y)
    assert est.estimate(images).y == pytest.approx(float(np.median([s.y for s in singles])))
    est.reset()
    assert est.estimate() is None
    # nobody on the bed: no estimate, and nothing enters the window
    empty = SimulatedPressureMat(None).read(0.0)
    assert est.update(empty) is None and est.estimate(empty) is None
    assert est.update(images[0]).y == pytest.approx(singles[0].y)
    # a plain device image (no geometry): a flat mat placed by its origin
    plain = devices.PressureImage(images[0].taxels, 0.0, images[0].pitch, images[0].origin)
    assert est.estimate(plain).y == pytest.approx(singles[0].y)


def test_interfaces():
    for e in (CenterOfPressureEstimator(), BodyFitEstimator(MALE), default_estimator(),
              default_estimator(MALE)):
        assert isinstance(e, HeadEstimator)
    assert isinstance(default_estimator(), CenterOfPressureEstimator)
    img = SimulatedPressureMat(MALE).read(0.0)
    est = default_estimator()
    est.update(img)
    x, y = est.estimate()[:2]  # what the bedside system reads
    assert isinstance(est.estimate(), HeadEstimate) and math.isfinite(x + y)


def test_study_people_span_the_study():
    masses = [p.body.mass for p in PEOPLE]
    statures = [p.body.stature for p in PEOPLE]
    assert len(PEOPLE) == 8 and {p.sex for p in PEOPLE} == {"female", "male"}
    assert min(masses) == 52 and max(masses) == 95
    assert min(statures) == 1.60 and max(statures) == 1.87
    assert study_people()[3].body == PEOPLE[3].body  # seeded
    model = known_model(PEOPLE[3])
    assert model.body.stature == PEOPLE[3].body.stature and model.body != PEOPLE[3].body


def test_table_columns_and_seeds():
    people = PEOPLE[:2]
    kw = dict(images=4, seed=3, warmup=2)
    rows = head_estimation_table(people, pooled=True, **kw)
    assert [list(r) for r in rows] == [list(COLUMNS)] * len(rows)
    assert COLUMNS[:7] == ("person", "estimator", "images", "error_y_mean_cm",
                           "error_y_std_cm", "error_x_mean_cm", "ms_per_image")
    assert [(r["person"], r["estimator"]) for r in rows] == [
        (people[0].name, "cop"), (people[0].name, "body_fit"), (people[1].name, "cop"),
        (people[1].name, "body_fit"), ("all", "cop"), ("all", "body_fit")]
    assert all(r["images"] == 4 for r in rows[:4]) and rows[-1]["images"] == 8
    for r in rows:
        assert all(math.isfinite(r[c]) for c in COLUMNS[2:])
    again = head_estimation_table(people, pooled=True, **kw)
    for a, b in zip(rows, again):
        assert {k: v for k, v in a.items() if k != "ms_per_image"} == {
            k: v for k, v in b.items() if k != "ms_per_image"}
    # ours beats the dissertation's on the same images
    run = run_head_estimation(people, **kw)
    assert run.errors[people[0].name, "body_fit"].shape == (4, 5)
    ours, theirs = rows[-1], rows[-2]
    assert ours["error_y_mean_cm"] < theirs["error_y_mean_cm"]


def test_study_sessions_vary_the_pose():
    # each person settles differently; the images then vary a little
    mat = SimulatedPressureMat(PEOPLE[2], pose=PoseVariation().session_pose(
        np.random.default_rng(1)), seed=1)
    poses = [r.truth.pose for r in mat.readings(3)]
    assert len({p.offset_y for p in poses}) == 3
    assert max(abs(p.offset_y - poses[0].offset_y) for p in poses) < 0.03


def test_png_written(tmp_path):
    mat = SimulatedPressureMat(MALE, pose=BedPose(offset_y=0.06), variation=STILL)
    r = mat.reading(0.0)
    ests = [CenterOfPressureEstimator().estimate(r.image), BodyFitEstimator(MALE).estimate(
        r.image)]
    out = plot_pressure_image(r.image, tmp_path / "mat.png", true_head=r.truth.head,
                              estimates=ests, title="test")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_bad_inputs():
    with pytest.raises(UnknownNameError, match="estimator"):
        run_head_estimation(PEOPLE[:1], images=1, estimators=("nope",))
    with pytest.raises(InvalidInputError, match="images"):
        run_head_estimation(PEOPLE[:1], images=0)
    with pytest.raises(InvalidInputError, match="window"):
        CenterOfPressureEstimator(window=0)
    with pytest.raises(InvalidInputError, match="design"):
        BodyFitEstimator(MALE, "magic")
    assert PersonOnBed(MALE).names[0] == "pelvis"
