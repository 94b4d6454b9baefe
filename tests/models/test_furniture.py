"""Furniture builders: geometry agrees with the support functions and the reference numbers."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from taskcentric.errors import InvalidInputError
from taskcentric.models import furniture as fu


def _compile(build, **kwargs):
    spec = mujoco.MjSpec()
    build(spec.worldbody, **kwargs)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return model, data


def _qpos(model, data, values: dict[str, float]) -> None:
    for name, value in values.items():
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_kinematics(model, data)


def _box_top_corners(model, data, name: str) -> np.ndarray:
    """World corners (4, 3) of the +z face of box geom ``name``."""
    g = model.geom(name)
    assert model.geom_type[g.id] == mujoco.mjtGeom.mjGEOM_BOX
    half = model.geom_size[g.id]
    R = data.geom_xmat[g.id].reshape(3, 3)
    local = np.array([[sx * half[0], sy * half[1], half[2]] for sx in (-1, 1) for sy in (-1, 1)])
    return data.geom_xpos[g.id] + local @ R.T


def _world_aabb(model, data, group: int = 1) -> tuple[np.ndarray, np.ndarray]:
    pts = []
    for i in range(model.ngeom):
        if model.geom_group[i] != group:
            continue
        c, h = model.geom_aabb[i, :3], model.geom_aabb[i, 3:]
        corners = c - h + 2 * h * np.array(list(np.ndindex(2, 2, 2)))
        R = data.geom_xmat[i].reshape(3, 3)
        pts.append(data.geom_xpos[i] + corners @ R.T)
    pts = np.concatenate(pts)
    return pts.min(axis=0), pts.max(axis=0)


# --- bed --------------------------------------------------------------------


def test_bed_names_are_prefixed_and_lowest_surface_is_at_reference_height():
    model, data = _compile(fu.add_bed)
    for i in range(model.ngeom):
        assert model.geom(i).name.startswith("bed/")
        assert model.geom_group[i] == 1
        assert model.geom_contype[i] == 0 and model.geom_conaffinity[i] == 0
    for name in ("bed/height", "bed/head_rest", "bed/leg_rest"):
        model.joint(name)
    top = _box_top_corners(model, data, "bed/mattress_seat")[:, 2]
    np.testing.assert_allclose(top, 0.58, atol=1e-9)
    lo, hi = _world_aabb(model, data)
    np.testing.assert_allclose([lo[0], hi[0]], [-0.06, 2.20], atol=1e-9)
    np.testing.assert_allclose([lo[1], hi[1]], [-0.983 / 2, 0.983 / 2], atol=1e-9)


def test_joint_ranges_are_in_radians_whatever_the_compiler_unit():
    for degree in (True, False):
        spec = mujoco.MjSpec()
        spec.compiler.degree = degree
        fu.add_bed(spec.worldbody)
        model = spec.compile()
        np.testing.assert_allclose(model.joint("bed/head_rest").range, [0, math.radians(75)])
        np.testing.assert_allclose(model.joint("bed/height").range, [0, 0.25])


@pytest.mark.parametrize("height", [0.0, 0.07, 0.25])
def test_height_joint_raises_mattress_by_exactly_the_set_amount(height):
    model, data = _compile(fu.add_bed)
    z0 = _box_top_corners(model, data, "bed/mattress_seat")[:, 2]
    _qpos(model, data, {"bed/height": height})
    z1 = _box_top_corners(model, data, "bed/mattress_seat")[:, 2]
    np.testing.assert_allclose(z1 - z0, height, atol=1e-12)
    support = fu.bed_support(fu.BedSpec(), height, 0.0)
    np.testing.assert_allclose(z1, support.surface_z, atol=1e-12)


@pytest.mark.parametrize("angle_deg", [0.0, 45.0, 75.0])
@pytest.mark.parametrize("height", [0.0, 0.2])
def test_head_rest_support_plane_agrees_with_the_built_geometry(angle_deg, height):
    spec = fu.BedSpec()
    theta = math.radians(angle_deg)
    model, data = _compile(fu.add_bed, spec=spec)
    _qpos(model, data, {"bed/height": height, "bed/head_rest": theta})
    s = fu.bed_support(spec, height, theta)
    assert s.head_rest == pytest.approx(theta)
    assert s.surface_z == pytest.approx(spec.mattress_top_z + height)
    normal = np.array([math.sin(theta), 0.0, math.cos(theta)])
    along = np.array([-math.cos(theta), 0.0, math.sin(theta)])  # from hinge toward the head
    hinge = np.array([s.hinge_x, 0.0, s.hinge_z])
    corners = _box_top_corners(model, data, "bed/head_rest_mattress")
    # every corner of the top face lies on the plane through the hinge line
    np.testing.assert_allclose((corners - hinge) @ normal, 0.0, atol=1e-9)
    # and the face runs from the hinge line to head_rest_length along the slope
    np.testing.assert_allclose(sorted((corners - hinge) @ along), [0, 0, 0.68, 0.68], atol=1e-9)
    # the flat section's top meets the hinge line too
    seat = _box_top_corners(model, data, "bed/mattress_seat")
    assert seat[:, 0].min() == pytest.approx(s.hinge_x)
    np.testing.assert_allclose(seat[:, 2], s.surface_z, atol=1e-9)
    site = data.site_xpos[model.site("bed/head_rest_hinge").id]
    np.testing.assert_allclose(site, hinge, atol=1e-9)


def test_head_rest_rises_on_the_head_side():
    model, data = _compile(fu.add_bed)
    _qpos(model, data, {"bed/head_rest": math.radians(60)})
    corners = _box_top_corners(model, data, "bed/head_rest_mattress")
    assert corners[:, 2].max() > 0.58 + 0.5  # 0.68 * sin 60 = 0.59
    assert corners[:, 0].max() <= 0.755 + 1e-9


def test_bed_support_rejects_out_of_range_values():
    with pytest.raises(InvalidInputError, match=r"bed/head_rest.*\[0, 1\.309"):
        fu.bed_support(fu.BedSpec(), 0.0, math.radians(80))
    with pytest.raises(InvalidInputError, match=r"bed/height"):
        fu.bed_support(fu.BedSpec(), 0.3, 0.0)


@pytest.mark.parametrize(
    "build",
    [
        fu.add_bed,
        fu.add_wall,
        fu.add_wheelchair,
        fu.add_nightstand,
        fu.add_overbed_table,
        fu.add_laptop,
    ],
)
def test_inflation_grows_every_collision_geom_by_the_margin(build):
    exact, _ = _compile(build, inflate_m=0.0)
    grown, _ = _compile(build, inflate_m=0.03)
    assert exact.ngeom == grown.ngeom > 0
    for i in range(exact.ngeom):
        t = exact.geom_type[i]
        if t == mujoco.mjtGeom.mjGEOM_BOX:
            np.testing.assert_allclose(grown.geom_size[i], exact.geom_size[i] + 0.03)
        elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
            np.testing.assert_allclose(grown.geom_size[i, :2], exact.geom_size[i, :2] + 0.03)
        else:
            pytest.fail(f"unexpected geom type {t}")


def test_negative_inflation_is_refused():
    with pytest.raises(InvalidInputError, match="inflate_m"):
        _compile(fu.add_bed, inflate_m=-0.01)


# --- wall -------------------------------------------------------------------


def test_wall_face_is_at_the_placement_and_spans_the_reference_extent():
    model, data = _compile(fu.add_wall, placement=fu.Placement(x=-0.09))
    lo, hi = _world_aabb(model, data)
    assert hi[0] == pytest.approx(-0.09)
    np.testing.assert_allclose([lo[1], hi[1], lo[2], hi[2]], [-1.5, 1.5, 0.0, 2.5])


# --- wheelchair ---------------------------------------------------------------


def test_wheelchair_envelope_matches_the_reference_mesh():
    model, data = _compile(fu.add_wheelchair)
    lo, hi = _world_aabb(model, data)
    assert lo[0] == pytest.approx(-0.067, abs=1e-3)
    assert hi[0] == pytest.approx(1.226, abs=1e-3)
    assert hi[2] == pytest.approx(1.194, abs=0.01)
    assert lo[2] == pytest.approx(0.0, abs=1e-9)
    assert 0.33 <= hi[1] <= 0.37 and lo[1] == pytest.approx(-hi[1])


def test_wheelchair_support_agrees_with_the_built_geometry():
    spec = fu.WheelchairSpec()
    placement = fu.Placement(x=0.4, y=-0.2, z=0.0, yaw=0.0)
    model, data = _compile(fu.add_wheelchair, spec=spec, placement=placement)
    s = fu.wheelchair_support(spec, placement)
    seat = _box_top_corners(model, data, "wheelchair/seat")
    np.testing.assert_allclose(seat[:, 2], s.seat_z)
    assert seat[:, 0].min() == pytest.approx(s.seat_back_x)
    assert seat[:, 1].mean() == pytest.approx(s.seat_y)
    for name in ("wheelchair/table_front", "wheelchair/table_left", "wheelchair/table_right"):
        np.testing.assert_allclose(_box_top_corners(model, data, name)[:, 2], s.table_z)
    # the backrest's front face passes through the seat-back line, reclined back
    g = model.geom("wheelchair/backrest").id
    R = data.geom_xmat[g].reshape(3, 3)
    front_point = data.geom_xpos[g] + R[:, 0] * model.geom_size[g, 0]
    line = np.array([s.seat_back_x, s.seat_y, s.seat_z])
    assert (line - front_point) @ R[:, 0] == pytest.approx(0.0, abs=1e-9)
    assert math.acos(R[2, 2]) == pytest.approx(s.backrest_recline)
    assert R[0, 2] < 0  # the top leans toward -x, away from where the person faces
    # the tray is in front of the torso: its front part starts ahead of the backrest
    front = _box_top_corners(model, data, "wheelchair/table_front")
    assert front[:, 0].min() > s.seat_back_x


def test_wheelchair_support_follows_a_rotated_placement():
    placement = fu.Placement(x=1.0, y=0.5, yaw=math.radians(90))
    model, data = _compile(fu.add_wheelchair, placement=placement)
    s = fu.wheelchair_support(fu.WheelchairSpec(), placement)
    site = data.site_xpos[model.site("wheelchair/seat_back").id]
    np.testing.assert_allclose(site, [s.seat_back_x, s.seat_y, s.seat_z], atol=1e-9)
    assert s.yaw == pytest.approx(math.radians(90))


# --- laptop and vision rays ---------------------------------------------------


def test_laptop_corner_sites_match_the_screen_face():
    spec = fu.LaptopSpec()
    placement = fu.Placement(x=1.0, y=0.1, z=0.95, yaw=math.pi)
    model, data = _compile(fu.add_laptop, spec=spec, placement=placement)
    sites = np.array([data.site_xpos[model.site(f"laptop/screen_corner_{i}").id] for i in range(4)])
    np.testing.assert_allclose(sites, placement.apply(fu.laptop_screen_corners(spec)), atol=1e-9)
    # corners lie on the front face of the screen geom
    g = model.geom("laptop/screen").id
    R = data.geom_xmat[g].reshape(3, 3)
    face = data.geom_xpos[g] + R[:, 0] * model.geom_size[g, 0]
    np.testing.assert_allclose((sites - face) @ R[:, 0], 0.0, atol=1e-9)
    assert np.linalg.norm(sites[2] - sites[1]) == pytest.approx(spec.screen_height)
    # with yaw 180 deg the screen faces -x: its normal points toward smaller x
    assert R[0, 0] < 0


def test_vision_rays_shape_and_crossing():
    eyes = np.array([[0.5, 0.03, 1.1], [0.5, -0.03, 1.1]])
    corners = fu.laptop_screen_corners(fu.LaptopSpec()) + np.array([1.0, 0.0, 0.95])
    segments = fu.vision_rays(eyes, corners)
    assert segments.shape == (8, 2, 3)
    np.testing.assert_allclose(segments[5], [eyes[1], corners[1]])
    on_ray = 0.3 * segments[5, 0] + 0.7 * segments[5, 1]
    far = np.array([0.5, 1.0, 0.3])
    near = on_ray + np.array([0.0, 0.0, 0.02])
    crossed = fu.crosses_rays(np.stack([on_ray, far, near]), segments, radius=0.01)
    assert crossed.tolist() == [True, False, False]
    assert fu.crosses_rays(near[None], segments, radius=0.03).tolist() == [True]
    # beyond the end of the segment does not count
    beyond = segments[5, 1] + 0.1 * (segments[5, 1] - segments[5, 0])
    assert not fu.crosses_rays(beyond[None], segments[5:6], radius=0.01)[0]


def test_vision_rays_refuses_bad_shapes():
    with pytest.raises(InvalidInputError, match=r"\(k, 3\)"):
        fu.vision_rays(np.zeros((2, 2)), np.zeros((4, 3)))


def test_add_vision_rays_adds_a_visual_and_a_collision_copy():
    segments = fu.vision_rays([[0.5, 0.0, 1.1]], fu.laptop_screen_corners(fu.LaptopSpec()))
    spec = mujoco.MjSpec()
    names = fu.add_vision_rays(spec.worldbody, segments, radius=0.005, inflate_m=0.03)
    model = spec.compile()
    assert names == [f"laptop/ray_{i}_collision" for i in range(4)]
    for i in range(4):
        vis, col = model.geom(f"laptop/ray_{i}"), model.geom(f"laptop/ray_{i}_collision")
        assert model.geom_group[vis.id] == fu.VISUAL_GROUP
        assert model.geom_group[col.id] == fu.RAY_COLLISION_GROUP
        assert model.geom_size[col.id, 0] == pytest.approx(0.035)
        length = np.linalg.norm(segments[i, 1] - segments[i, 0])
        assert 2 * model.geom_size[vis.id, 1] == pytest.approx(length)
