"""Capability map: plausible reach profile, torso shift, files, cache and reproducibility."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from taskcentric.errors import InvalidInputError, ModelFileError
from taskcentric.evaluation.capability_map import (
    CapabilityMap,
    arm_reach,
    cache_path,
    cached,
    default_cache_dir,
    shoulder_origin,
)
from taskcentric.kinematics.solvers import make_solver
from taskcentric.models.robot import ArmKinematics, load_robot

RES = 0.15
N_ORIENT = 16


@pytest.fixture(scope="module")
def kin() -> ArmKinematics:
    return ArmKinematics(load_robot("pr2"), "left")


@pytest.fixture(scope="module")
def solver(kin):
    return make_solver("pr2_analytic", kin, 0.1)


@pytest.fixture(scope="module")
def cmap(kin, solver) -> CapabilityMap:
    return CapabilityMap.build(kin, solver, resolution=RES, n_orientations=N_ORIENT, seed=0)


def test_reach_of_the_pr2_arm(kin):
    assert arm_reach(kin) == pytest.approx(0.1 + 0.4 + 0.321 + 0.18)
    np.testing.assert_allclose(shoulder_origin(kin, 0.2), [-0.05, 0.188, 0.939675])


def test_comfortable_point_scores_well_and_far_point_zero(cmap, kin):
    sh = shoulder_origin(kin, 0.0)
    near = cmap.score((sh + [0.6, 0.0, 0.0])[None], 0.0)
    far = cmap.score((sh + [1.3, 0.0, 0.0])[None], 0.0)
    assert near[0] > 0.3
    assert far[0] == 0.0


def test_scores_rise_then_fall_along_a_ray(cmap, kin):
    sh = shoulder_origin(kin, 0.0)
    d = np.arange(0.0, 1.2, RES)
    s = cmap.score(sh + d[:, None] * np.array([1.0, 0.0, 0.0]), 0.0)
    peak = int(np.argmax(s))
    assert 0 < peak < len(d) - 1
    assert s[peak] > s[0] and s[peak] > s[-1]
    assert s[-1] == 0.0  # beyond reach


def test_scores_are_fractions_and_zero_outside_sphere(cmap, kin):
    g = cmap.grid
    assert g.min() >= 0.0 and g.max() <= 1.0
    np.testing.assert_allclose(g * N_ORIENT, np.rint(g * N_ORIENT))
    centres = cmap.voxel_centres()
    dist = np.linalg.norm(centres - shoulder_origin(kin, 0.0), axis=-1)
    assert np.all(g[dist > cmap.radius] == 0.0)
    # the sphere reaches the cube's faces but not its corners
    assert cmap.radius == pytest.approx(arm_reach(kin) + 0.05)


def test_outside_the_grid_scores_zero(cmap):
    pts = np.array([[10.0, 0.0, 0.0], [0.0, -10.0, 1.0], [0.0, 0.0, -5.0]])
    np.testing.assert_array_equal(cmap.score(pts, 0.0), 0.0)


def test_torso_shift_is_a_translation(cmap, kin):
    rng = np.random.default_rng(3)
    p = shoulder_origin(kin, 0.2) + rng.uniform(-0.9, 0.9, (200, 3))
    shifted = cmap.score(p, torso=0.2)
    direct = cmap.score(p - [0.0, 0.0, 0.2], torso=0.0)
    np.testing.assert_array_equal(shifted, direct)
    assert shifted.max() > 0.0
    # per-point torso heights broadcast the same way
    t = rng.uniform(0.0, 0.3, 200)
    np.testing.assert_array_equal(
        cmap.score(p, t), cmap.score(p - t[:, None] * [0.0, 0.0, 1.0], 0.0)
    )


def test_torso_shift_matches_a_map_built_at_that_torso(cmap, kin, solver):
    # exact for the PR2: the whole arm rides on a vertical prismatic torso
    up = CapabilityMap.build(kin, solver, resolution=RES, n_orientations=N_ORIENT, torso=0.3)
    np.testing.assert_array_equal(up.grid, cmap.grid)
    np.testing.assert_allclose(up.origin, cmap.origin + [0.0, 0.0, 0.3])


def test_bad_points_shape_is_refused(cmap):
    with pytest.raises(InvalidInputError, match=r"points_base shape"):
        cmap.score(np.zeros((4, 2)), 0.0)


def test_save_load_round_trip_is_exact(cmap, kin, solver, tmp_path):
    path = cmap.save(tmp_path / "m.npz")
    back = CapabilityMap.load(path, kin, solver)
    np.testing.assert_array_equal(back.grid, cmap.grid)
    np.testing.assert_array_equal(back.origin, cmap.origin)
    for name in ("resolution", "n_orientations", "torso", "radius", "seed", "arm", "robot"):
        assert getattr(back, name) == getattr(cmap, name)
    assert (back.solver_step, back.model_hash, back.version) == (
        cmap.solver_step,
        cmap.model_hash,
        cmap.version,
    )
    with np.load(path, allow_pickle=False) as z:  # readable without pickle
        assert set(z.files) >= {"grid", "origin", "version", "model_hash"}


def test_load_refuses_other_solver_step(cmap, kin, tmp_path):
    path = cmap.save(tmp_path / "m.npz")
    other = make_solver("pr2_analytic", kin, 0.2)
    with pytest.raises(ModelFileError, match=r"m\.npz.*solver_step"):
        CapabilityMap.load(path, kin, other)


def test_load_refuses_other_arm(cmap, tmp_path):
    path = cmap.save(tmp_path / "m.npz")
    right = ArmKinematics(load_robot("pr2"), "right")
    with pytest.raises(ModelFileError, match=r"m\.npz.*arm is 'left'.*'right'"):
        CapabilityMap.load(path, right, make_solver("pr2_analytic", right, 0.1))


def test_load_refuses_a_non_map(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, grid=np.zeros(3))
    with pytest.raises(ModelFileError, match=r"bad\.npz.*missing field"):
        CapabilityMap.load(bad)
    with pytest.raises(ModelFileError, match=r"no such"):
        CapabilityMap.load(tmp_path / "absent.npz")


def test_cached_builds_once_then_loads(kin, solver, tmp_path, monkeypatch):
    kw = dict(resolution=0.25, n_orientations=4)
    calls = []
    first = cached(kin, solver, tmp_path, progress=lambda d, t: calls.append((d, t)), **kw)
    path = cache_path(kin, solver, tmp_path, **kw)
    assert path.is_file() and path.name.startswith("capability_left_0.25_4_")
    assert calls and calls[-1][0] == calls[-1][1]  # progress ran to the end
    mtime = path.stat().st_mtime_ns

    def no_build(*a, **k):
        raise AssertionError("cached() rebuilt a map it had on disk")

    monkeypatch.setattr(CapabilityMap, "build", no_build)
    second = cached(kin, solver, tmp_path, **kw)
    assert path.stat().st_mtime_ns == mtime
    np.testing.assert_array_equal(second.grid, first.grid)


def test_cache_name_depends_on_build_arguments(kin, solver, tmp_path):
    a = cache_path(kin, solver, tmp_path, resolution=0.1, n_orientations=16)
    assert a != cache_path(kin, solver, tmp_path, resolution=0.1, n_orientations=16, seed=1)
    assert a != cache_path(kin, solver, tmp_path, resolution=0.1, n_orientations=16, torso=0.1)
    other = make_solver("pr2_analytic", kin, 0.2)
    assert a != cache_path(kin, other, tmp_path, resolution=0.1, n_orientations=16)


def test_default_cache_dir_respects_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "taskcentric"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir() == Path.home() / ".cache" / "taskcentric"


def test_reproducible_for_a_seed(cmap, kin, solver):
    again = CapabilityMap.build(kin, solver, resolution=RES, n_orientations=N_ORIENT, seed=0)
    np.testing.assert_array_equal(again.grid, cmap.grid)
    other = CapabilityMap.build(kin, solver, resolution=RES, n_orientations=N_ORIENT, seed=1)
    assert not np.array_equal(other.grid, cmap.grid)


def test_progress_reports_every_voxel(kin, solver):
    seen = []
    CapabilityMap.build(
        kin, solver, resolution=0.3, n_orientations=2, progress=lambda d, t: seen.append((d, t))
    )
    done = [d for d, _ in seen]
    assert done[0] == 0 and done == sorted(done) and done[-1] == seen[-1][1] > 0
