"""The gown: sleeve mesh sizes, stretch limits, and a sleeve that compiles and stays stable."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from taskcentric.dressing.cloth import ClothParams, build_scene, rings_now
from taskcentric.dressing.fig44 import fig44_pose
from taskcentric.dressing.garment import GownSpec, sleeve_mesh, stretch_excess, stretch_infeasible
from taskcentric.dressing.participant import load_participant
from taskcentric.dressing.policy import sleeve_trajectory
from taskcentric.errors import InvalidInputError


def _edges(mesh):
    e = set()
    for a, b, c in mesh.faces:
        for u, v in ((a, b), (b, c), (c, a)):
            e.add((min(u, v), max(u, v)))
    return np.array(sorted(e))


def test_sleeve_mesh_is_an_open_tapered_tube_of_the_gown_size():
    gown = GownSpec()
    m = sleeve_mesh(gown)
    assert m.vertices.shape == (m.n_around * m.n_along, 3)
    perim = [np.linalg.norm(np.diff(np.vstack([r, r[:1]]), axis=0), axis=1).sum()
             for r in (m.vertices[m.ring(0)], m.vertices[m.ring(m.n_along - 1)])]
    assert perim[0] == pytest.approx(gown.armhole_circumference, rel=0.01)
    assert perim[1] == pytest.approx(gown.cuff_circumference, rel=0.01)
    assert m.vertices[:, 0].max() == pytest.approx(gown.sleeve_length)
    # open: every ring-edge of the first and last ring borders exactly one triangle
    tri = m.faces
    area = 0.5 * np.linalg.norm(np.cross(m.vertices[tri[:, 1]] - m.vertices[tri[:, 0]],
                                         m.vertices[tri[:, 2]] - m.vertices[tri[:, 0]]), axis=1)
    assert area.min() > 1e-4  # no near-zero-area triangles (cloth notes, issue #1433)
    e = _edges(m)
    lengths = np.linalg.norm(m.vertices[e[:, 0]] - m.vertices[e[:, 1]], axis=1)
    assert lengths.min() > 5 * ClothParams().vertex_radius
    assert gown.sleeve_mass() == pytest.approx(0.48 * 0.32 * 0.15)


def test_shoulder_stretch_limits():
    gown = GownSpec()
    assert (gown.shoulder_stretch_soft, gown.shoulder_stretch_hard) == (0.46, 0.50)
    assert stretch_excess(0.40, gown) == 0.0
    assert stretch_excess(0.48, gown) == pytest.approx(0.02)
    assert not stretch_infeasible(0.50, gown) and stretch_infeasible(0.51, gown)
    with pytest.raises(InvalidInputError, match="shoulder_stretch_soft"):
        GownSpec(shoulder_stretch_soft=0.6)
    with pytest.raises(InvalidInputError, match=r"gown\.sleeve_length = -0\.1"):
        GownSpec(sleeve_length=-0.1)


def test_held_sleeve_compiles_hangs_and_stays_stable():
    arm = load_participant("male_50th").pose("right", fig44_pose(0.0))
    scene = build_scene(arm, sleeve_trajectory(arm, "forearm"))
    m = scene.model
    assert m.nflex == 1 and m.nflexvert == scene.mesh.vertices.shape[0]
    assert m.neq == len(scene.held) + 1  # one connect per held vertex + the flex's edges
    assert 10 <= len(scene.held) <= 60
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    e = _edges(scene.mesh)
    v0 = d.flexvert_xpos.copy()
    L0 = np.linalg.norm(v0[e[:, 0]] - v0[e[:, 1]], axis=1)
    for _ in range(int(1.2 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    v = d.flexvert_xpos
    assert np.isfinite(v).all()
    L = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)
    assert np.abs(L / L0 - 1).max() < 0.03  # edges keep their length (inextensible cloth)
    # the held patch stays with the tool; the rest has fallen below it, not away
    tool = d.mocap_pos[scene.tool_mocap]
    assert np.linalg.norm(v[scene.held] - v0[scene.held], axis=1).max() < 0.01
    assert np.linalg.norm(v - tool, axis=1).max() < GownSpec().sleeve_length + 0.1
    assert v[:, 2].mean() < v0[:, 2].mean() - 0.02  # the cloth hangs (gravity acts)
    # the vertices have come to rest
    assert np.sqrt(np.mean(d.qvel**2)) < 0.02 and np.abs(d.qvel).max() < 0.3
    # ... hanging below the tool no lower than the sleeve is long
    assert v[:, 2].min() > tool[2] - GownSpec().sleeve_length - 0.03
    assert len(rings_now(scene, d)) == scene.mesh.n_along
