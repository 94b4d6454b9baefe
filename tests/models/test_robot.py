"""The PR2 description: FK against the reference URDF and pr2-ikfast, the MuJoCo model."""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError
from taskcentric.models.robot import ArmKinematics, add_robot, arm_joint_names, load_robot


def _random_q(rng, arm, n):
    lo, hi = arm.limits("hard")
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    return rng.uniform(lo, hi, (n, 7))


class UrdfChain:
    """An independent FK straight from the URDF text: rpy origins, axes, fixed joints."""

    def __init__(self, path, tip):
        root = ET.parse(path).getroot()
        by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
        chain = []
        link = tip
        while link != "base_link":
            j = by_child[link]
            chain.append(j)
            link = j.find("parent").get("link")
        self.joints = chain[::-1]

    def fk(self, values):
        T = np.eye(4)
        for j in self.joints:
            o = j.find("origin")
            xyz = np.array([float(v) for v in o.get("xyz", "0 0 0").split()])
            rpy = [float(v) for v in o.get("rpy", "0 0 0").split()]
            A = np.eye(4)
            A[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
            A[:3, 3] = xyz
            T = T @ A
            name, kind = j.get("name"), j.get("type")
            if kind in ("revolute", "continuous", "prismatic"):
                axis = np.array([float(v) for v in j.find("axis").get("xyz").split()])
                v = values.get(name, 0.0)
                M = np.eye(4)
                if kind == "prismatic":
                    M[:3, 3] = axis * v
                else:
                    M[:3, :3] = Rotation.from_rotvec(axis * v).as_matrix()
                T = T @ M
        return T


@pytest.mark.parametrize("side,prefix", [("left", "l"), ("right", "r")])
def test_fk_matches_reference_urdf(reference_dir, side, prefix):
    robot = load_robot("pr2")
    kin = ArmKinematics(robot, side)
    urdf = UrdfChain(reference_dir / "pr2" / "pr2.urdf", f"{prefix}_gripper_tool_frame")
    rng = np.random.default_rng(1)
    Q = _random_q(rng, kin.arm, 200)
    torso = rng.uniform(0.0, 0.33, 200)
    T = kin.fk(torso, Q)
    names = [j.name for j in kin.arm.joints]
    for i in range(200):
        ref = urdf.fk({"torso_lift_joint": torso[i], **dict(zip(names, Q[i]))})
        assert np.abs(T[i, :3, 3] - ref[:3, 3]).max() < 1e-9
        assert np.abs(T[i, :3, :3] - ref[:3, :3]).max() < 1e-9


@pytest.mark.parametrize("side", ["left", "right"])
def test_fk_matches_ikfast_fk(side):
    from taskcentric.kinematics.ikfast_backend import ikfast_fk

    kin = ArmKinematics(load_robot("pr2"), side)
    rng = np.random.default_rng(2)
    Q = _random_q(rng, kin.arm, 300)
    torso = rng.uniform(0.0, 0.33, 300)
    T = kin.fk(torso, Q)
    for i in range(300):
        ref = ikfast_fk(side, torso[i], Q[i])
        assert np.abs(T[i] - ref).max() < 1e-9


def test_tool_frame_at_zero():
    kin = ArmKinematics(load_robot("pr2"), "left")
    T = kin.fk(0.2, np.zeros((1, 7)))[0]
    np.testing.assert_allclose(T[:3, 3], [0.951, 0.188, 0.939675], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)


@pytest.mark.parametrize("side", ["left", "right"])
def test_jacobian_matches_finite_differences(side):
    kin = ArmKinematics(load_robot("pr2"), side)
    rng = np.random.default_rng(3)
    Q = _random_q(rng, kin.arm, 50)
    J = kin.jacobian(0.15, Q)
    eps = 1e-6
    for i in range(50):
        T0 = kin.fk(0.15, Q[i : i + 1])[0]
        for k in range(7):
            dq = np.zeros(7)
            dq[k] = eps
            Tp = kin.fk(0.15, (Q[i] + dq)[None])[0]
            Tm = kin.fk(0.15, (Q[i] - dq)[None])[0]
            lin = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
            dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * eps) @ T0[:3, :3].T
            ang = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
            np.testing.assert_allclose(J[i, :3, k], lin, atol=1e-7)
            np.testing.assert_allclose(J[i, 3:, k], ang, atol=1e-7)


def test_mujoco_model_tool_site_matches_fk():
    robot = load_robot("pr2")
    spec = mujoco.MjSpec()
    add_robot(spec, spec.worldbody, robot)
    m = spec.compile()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(4)
    for side in ("left", "right"):
        kin = ArmKinematics(robot, side)
        adr = [m.joint(n).qposadr[0] for n in arm_joint_names(robot, side)]
        for q in _random_q(rng, kin.arm, 20):
            d.qpos[:] = 0
            d.qpos[m.joint("robot/base_x").qposadr[0]] = 1.0
            d.qpos[m.joint("robot/base_theta").qposadr[0]] = 0.7
            d.qpos[m.joint("robot/torso").qposadr[0]] = 0.2
            d.qpos[adr] = q
            mujoco.mj_kinematics(m, d)
            b = m.body("robot/base_link").id
            world_T_base = np.eye(4)
            world_T_base[:3, :3] = d.xmat[b].reshape(3, 3)
            world_T_base[:3, 3] = d.xpos[b]
            T = world_T_base @ kin.fk(0.2, q[None])[0]
            s = m.site(f"robot/tool_{side}").id
            np.testing.assert_allclose(d.site_xpos[s], T[:3, 3], atol=1e-9)
            np.testing.assert_allclose(d.site_xmat[s].reshape(3, 3), T[:3, :3], atol=1e-9)
    # base_link sits 0.051 m above the floor
    assert m.body("robot/base_link").pos[2] == pytest.approx(0.051)


def test_limits_and_collision_shapes():
    robot = load_robot("pr2")
    lo, hi = robot.arm("left").limits("soft")
    assert lo[2] == pytest.approx(-0.65) and hi[2] == pytest.approx(3.75)
    assert np.isinf(lo[4]) and np.isinf(hi[6])
    assert robot.torso.soft == (0.0115, 0.325) and robot.torso.hard == (0.0, 0.33)
    base = next(s for s in robot.base_collision if s.name == "base")
    assert base.size[:2] == (0.668, 0.668)
    names = {s.name for s in robot.arm("right").collision}
    assert {"upper_arm", "forearm", "palm", "fingers"} <= names


def test_robot_file_errors(tmp_path):
    with pytest.raises(UnknownNameError, match="pr2"):
        load_robot("pr3")
    bad = tmp_path / "bot.yaml"
    bad.write_text(
        "name: x\nbase: {collision: [{type: sphere, radius: 0.3}]}\n"
        "torso: {joint: {name: t, origin: [0, 0], axis: [0,0,1], hard: [0, 0.3]}}\narms: {}\n"
    )
    with pytest.raises(InvalidInputError, match=r"torso\.joint\.origin = \[0, 0\].*a list of 3"):
        load_robot(str(bad))
    with pytest.raises(ModelFileError, match="no such robot file"):
        load_robot(str(tmp_path / "missing.yaml"))
    with pytest.raises(UnknownNameError, match="left"):
        load_robot("pr2").arm("middle")
