"""The simulated pressure mat: force balance, centre of pressure, occupancy, motion, seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taskcentric.bedside import devices
from taskcentric.bedside.estimation import study_people
from taskcentric.bedside.pressure import (
    COLS,
    GRAVITY,
    KPA_PER_MMHG,
    ROWS,
    STILL,
    BedPose,
    MatGeometry,
    PersonOnBed,
    PressureImage,
    SensorModel,
    SimPressureMat,
    SimulatedPressureMat,
    center_of_pressure,
    is_occupied,
    reading_of,
    sense,
)
from taskcentric.errors import InvalidInputError
from taskcentric.models import human

MALE = human.load_person("male_50th")
FEMALE = human.load_person("female_50th")
PEOPLE = study_people()
SMALL, TALL = PEOPLE[0], PEOPLE[-1]  # 1.60 m / 52 kg and 1.87 m / 95 kg


def _resultant_n(image: PressureImage) -> float:
    """The weight the mat's reading stands for: taxels on the raised head rest sense the
    normal part (cos a) of the weight resting there."""
    g = image.geometry
    c = np.where(g.u_centers() < g.hinge_u, math.cos(g.head_rest), 1.0)
    return float((image.taxels.sum(axis=1) / c).sum() * 1e3 * g.taxel_area)


# People wholly on the mat at every head-rest angle; the 50th-percentile male (2 % of
# his weight on his heels off the mat's foot end) up to 60 deg: at 75 deg the trunk's
# pressure, cos(75) = 0.26 of it, falls partly under the 1 mmHg dead band, and
# dividing by 0.26 to recover the weight leaves 5.2 % missing.
CASES = [(p, d) for p in (SMALL, FEMALE) for d in (0, 30, 60, 75)] + [
    (MALE, d) for d in (0, 30, 60)]


@pytest.mark.parametrize(("person", "deg"), CASES, ids=lambda c: getattr(c, "name", c))
def test_total_force_is_the_weight(person, deg):
    mat = SimulatedPressureMat(person, head_rest=math.radians(deg), seed=3)
    W = person.body.mass * GRAVITY
    for r in mat.readings(3):
        # the mattress carries the whole weight (the physics, before the mat's crop)
        assert r.load.support_n.sum() == pytest.approx(W, rel=1e-4)
        # the mat's noisy reading, on the incline divided by cos(a), within 5 %
        assert _resultant_n(r.image) == pytest.approx(W, rel=0.05)
        if deg == 0:
            assert r.image.force_n == pytest.approx(W, rel=0.05)
        else:  # the head rest's part is sensed along its normal: less than the weight
            assert r.image.force_n < 0.99 * W


def test_tall_persons_heels_lie_off_the_mat():
    # the mat (1.83 m) starts at the mattress's head end: a 1.87 m person's heels
    # rest on the 0.19 m beyond it, which the mat does not sense
    r = reading_of(TALL)
    W = TALL.body.mass * GRAVITY
    assert r.load.grid_kpa.sum() * 1e3 * r.image.geometry.taxel_area == pytest.approx(W,
                                                                                      rel=1e-4)
    assert 0.95 * W < r.image.force_n < 0.99 * W
    noisy = SimulatedPressureMat(TALL, seed=1).read(0.0)
    assert noisy.force_n == pytest.approx(W, rel=0.05)


@pytest.mark.parametrize("pose", [
    BedPose(),
    BedPose(offset_y=-0.05, yaw=math.radians(6), shoulder_abduction=(math.radians(18), 0.0),
            hip_abduction=(0.0, math.radians(12)), neck_rotation=math.radians(30)),
])  # fmt: skip
def test_centre_of_pressure_under_the_centre_of_mass(pose):
    # Every segment settles with its pressure centred under its centre of mass, so the
    # noiseless image's CoP is the body's CoM to the solver's tolerance, 0.1 mm (the
    # 1.60 m person lies wholly on the mat). The noisy image: 5 mm, > 10x the CoP's
    # spread from the 5 % gain errors over ~400 loaded taxels (~0.3 mm) and well under
    # the 28.6 mm pitch.
    r = reading_of(SMALL, pose)
    g = r.image.geometry
    com = r.truth.center_of_mass
    u, v = center_of_pressure(r.image)
    assert u == pytest.approx(com[0] - g.top_x, abs=1e-4)
    assert v == pytest.approx(com[1] - g.center_y, abs=1e-4)
    mat = SimulatedPressureMat(SMALL, pose=pose, variation=STILL, seed=7)
    for reading in mat.readings(3):
        u, v = center_of_pressure(reading.image)
        assert u == pytest.approx(com[0] - g.top_x, abs=0.005)
        assert v == pytest.approx(com[1] - g.center_y, abs=0.005)


def test_each_segment_balances():
    # (limbs kept on the mattress: a hand over its edge cannot centre its support)
    r = reading_of(MALE, BedPose(yaw=0.06, shoulder_abduction=(0.25, 0.1)),
                   head_rest=math.radians(45))
    L = r.load
    on = L.in_contact
    assert not on[r.truth.body.names.index("neck")]  # the neck does not touch the mattress
    assert L.effective_mass.sum() == pytest.approx(MALE.body.mass)
    np.testing.assert_allclose(L.support_n[on], L.effective_mass[on] * GRAVITY, rtol=1e-4)
    np.testing.assert_allclose(L.cop[on], L.target[on], atol=2e-4)


def test_occupancy():
    empty = SimulatedPressureMat(None, seed=2)
    for r in empty.readings(5):
        assert r.truth is None
        assert r.image.load_kg < 1.0
        assert not r.image.occupied and not is_occupied(r.image)
    for deg in (0, 75):
        img = SimulatedPressureMat(SMALL, head_rest=math.radians(deg)).read(0.0)
        assert img.occupied and img.load_kg > 35.0
    assert not is_occupied(SimulatedPressureMat(SMALL).read(0.0), threshold_kg=60.0)


def test_image_moves_with_the_person():
    base = reading_of(FEMALE)
    side = reading_of(FEMALE, BedPose(offset_y=0.10))
    up = reading_of(FEMALE, BedPose(offset_x=-0.05))  # toward the head: heels stay on
    u0, v0 = center_of_pressure(base.image)
    u1, v1 = center_of_pressure(side.image)
    u2, v2 = center_of_pressure(up.image)
    assert v1 - v0 == pytest.approx(0.10, abs=1e-3) and u1 == pytest.approx(u0, abs=1e-3)
    assert u2 - u0 == pytest.approx(-0.05, abs=1e-3) and v2 == pytest.approx(v0, abs=1e-3)
    assert side.truth.head[1] - base.truth.head[1] == pytest.approx(0.10)
    # the head's own blob moves with it: its rows' load shifts by 10 cm
    rows = slice(0, int(0.42 / base.image.geometry.pitch))
    cols = base.image.geometry.v_centers()
    c0 = (base.image.taxels[rows].sum(0) @ cols) / base.image.taxels[rows].sum()
    c1 = (side.image.taxels[rows].sum(0) @ cols) / side.image.taxels[rows].sum()
    assert c1 - c0 == pytest.approx(0.10, abs=3e-3)


def test_pose_varies_between_images_and_truth_follows():
    mat = SimulatedPressureMat(MALE, seed=11)
    a, b = mat.readings(2)
    assert not np.array_equal(a.image.taxels, b.image.taxels)
    assert a.truth.pose != b.truth.pose
    assert np.linalg.norm(a.truth.head - b.truth.head) < 0.05
    assert a.image.time == 0.0 and b.image.time == pytest.approx(0.2)
    hu, hv = a.truth.head_uv
    assert hv == pytest.approx(a.truth.head[1])
    assert hu == pytest.approx(a.truth.head[0] - a.image.geometry.top_x)


def test_seeded_reproducibility():
    m1 = SimulatedPressureMat(MALE, seed=5)
    m2 = SimulatedPressureMat(MALE, seed=5)
    late = m2.read(3.0)  # any frame, in any order
    first = m2.read(0.0)
    np.testing.assert_array_equal(m1.read(0.0).taxels, first.taxels)
    np.testing.assert_array_equal(m1.read(3.1).taxels, late.taxels)  # same frame (5 Hz)
    assert m1.read(0.0) is m1.read(0.1)  # a frame is held until the next
    other = SimulatedPressureMat(MALE, seed=6).read(0.0)
    assert not np.array_equal(other.taxels, first.taxels)


def test_image_format():
    img = SimulatedPressureMat(MALE).read(0.4)
    assert isinstance(img, devices.PressureImage)
    assert img.taxels.shape == (ROWS, COLS) == (64, 27)
    assert img.pitch == 0.0286 and img.time == pytest.approx(0.4)
    assert img.total_force == pytest.approx(img.force_n)
    # origin: the bed-frame centre of taxel (0, 0), half a pitch in from the corner
    g = img.geometry
    assert img.origin == pytest.approx((g.top_x + 0.0143, -13 * 0.0286))
    assert img.taxels.min() >= 0.0
    # the head end is row 0: the head's load is in the top rows, the feet's at the bottom
    rows = img.taxels.sum(axis=1)
    assert rows[:5].sum() == 0.0 and rows[5:15].sum() > 0.0


def test_mat_geometry_round_trip():
    for deg in (0.0, 40.0):
        g = MatGeometry.on_bed(head_rest=math.radians(deg), height=0.1)
        u = np.array([0.05, 0.4, 0.55, 0.8, 1.5])  # (not in the crease's valley)
        v = np.array([-0.3, 0.0, 0.1, 0.2, 0.35])
        p = g.uv_to_bed(u, v, 0.07)
        uu, vv, hh = g.bed_to_uv(p)
        np.testing.assert_allclose(uu, u, atol=1e-9)
        np.testing.assert_allclose(vv, v, atol=1e-9)
        np.testing.assert_allclose(hh, 0.07, atol=1e-9)
        np.testing.assert_allclose(g.surface_height(p), 0.07, atol=1e-9)
    g = MatGeometry.on_bed(head_rest=math.radians(90 - 30))
    top = g.uv_to_bed(0.0, 0.0)
    assert top[2] == pytest.approx(g.surface_z + g.hinge_u * math.sin(math.radians(60)))


def test_sensor_dead_band_and_saturation():
    p = np.zeros((6, 6))
    p[1, 1], p[2, 2], p[4, 4] = 0.5 * KPA_PER_MMHG, 5.0, 1e3
    s = SensorModel(blur_sigma=0.0, gain_sigma=0.0, read_sigma=0.0, noise_kpa=0.0)
    out = sense(p, s, np.random.default_rng(0))
    assert out[1, 1] == 0.0 and out[2, 2] == 5.0 and out[4, 4] == s.saturation_kpa
    assert s.saturation_kpa == pytest.approx(200 * KPA_PER_MMHG)
    np.testing.assert_array_equal(sense(p, SensorModel.ideal(), None), p)
    blurred = sense(p * (p < 100), SensorModel(0.35, 0.0, 0.0, 0.0, 0.0, math.inf), None)
    assert blurred.sum() == pytest.approx((p * (p < 100)).sum())  # blur conserves force


def test_person_on_bed_matches_the_scene():
    from taskcentric.models.scene import Scene

    scene = Scene("bed", "female_50th", variant="exact")
    scene.configure({"bed/height": 0.1, "bed/head_rest": math.radians(30),
                     "person/offset_y": 0.05})
    mat = SimulatedPressureMat.from_scene(scene, variation=STILL)
    r = mat.reading(0.0)
    np.testing.assert_allclose(r.truth.head, scene.world_T_frame("head")[:3, 3], atol=1e-9)
    body = PersonOnBed(FEMALE).pose(BedPose(offset_y=0.05), 0.1, math.radians(30))
    np.testing.assert_allclose(body.frames["mouth"], scene.world_T_frame("mouth")[:3, 3],
                               atol=1e-9)


def test_sim_device_follows_the_world():
    from taskcentric.bedside.sim.world import SimWorld, Truth

    world = SimWorld("bed", "male_50th", truth=Truth(offset_y=0.1), seed=4)
    mat = SimPressureMat(world)
    assert isinstance(mat, devices.PressureMat)
    r = mat.reading()
    assert mat.occupied() is True
    assert r.truth.head[1] == pytest.approx(0.1, abs=0.03)
    assert r.image.geometry.head_rest == pytest.approx(world.get("bed/head_rest"))
    world.truth.present = False
    world.time = 1.0
    assert mat.occupied() is False
    world.faults = {"mat_unplugged": 0.5}
    assert mat.read() is None and mat.occupied() is None


def test_bad_inputs():
    with pytest.raises(InvalidInputError, match="seed"):
        SimulatedPressureMat(MALE, seed=-1)
    with pytest.raises(InvalidInputError, match="time >= 0"):
        SimulatedPressureMat(MALE).read(-0.2)
    with pytest.raises(InvalidInputError, match="bed/head_rest"):
        MatGeometry.on_bed(head_rest=math.radians(80))
    with pytest.raises(InvalidInputError, match="stiffness"):
        from taskcentric.bedside.pressure import Mattress

        Mattress(stiffness=0.0)
