"""The ``taskcentric`` command: one entry point with subcommands.

User mistakes (unknown names, bad values, unreadable files) end with exit code
2 and one line naming the input, what is wrong and what would be valid.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from taskcentric import __version__  # noqa: E402
from taskcentric.errors import InvalidInputError, TaskcentricError  # noqa: E402

ARMS = ("left", "right")


class _Parser(argparse.ArgumentParser):
    """argparse that reports a mistake on one line (with the valid choices) and exits 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def _floats(text: str, n: int, name: str) -> np.ndarray:
    parts = [p for p in text.replace(" ", "").split(",") if p != ""]
    try:
        vals = np.array([float(p) for p in parts])
    except ValueError:
        raise InvalidInputError(name, text, f"{n} comma-separated numbers") from None
    if vals.shape != (n,) or not np.all(np.isfinite(vals)):
        raise InvalidInputError(name, text, f"{n} comma-separated finite numbers")
    return vals


def _torso(robot, value: float) -> float:
    lo, hi = robot.torso.hard or (-np.inf, np.inf)
    if not lo <= value <= hi:
        raise InvalidInputError("--torso", value, f"a torso height in [{lo}, {hi}] m")
    return value


def _print(obj: object, as_json: bool) -> None:
    if as_json:
        print(json.dumps(obj))
    else:
        for k, v in obj.items():  # type: ignore[union-attr]
            print(f"{k}: {v}")


# ---------------------------------------------------------------------------- fk / ik


def cmd_fk(args: argparse.Namespace) -> int:
    from taskcentric.models.robot import ArmKinematics, load_robot
    from taskcentric.spatial import matrix_to_quat_xyzw

    robot = load_robot(args.robot)
    kin = ArmKinematics(robot, args.arm)
    q = _floats(args.q, kin.n_joints, "--q")
    T = kin.fk(_torso(robot, args.torso), q[None])[0]
    out = {
        "frame": "base_link",
        "position": [float(v) for v in T[:3, 3]],
        "quaternion_xyzw": [float(v) for v in matrix_to_quat_xyzw(T[:3, :3])],
    }
    _print(out, args.json)
    return 0


def cmd_ik(args: argparse.Namespace) -> int:
    from taskcentric.kinematics.solvers import make_solver
    from taskcentric.models.robot import ArmKinematics, load_robot
    from taskcentric.spatial import make_transform, quat_xyzw_to_matrix, rotation_angle

    robot = load_robot(args.robot)
    kin = ArmKinematics(robot, args.arm)
    p = _floats(args.position, 3, "--position")
    quat = _floats(args.quaternion, 4, "--quaternion")
    if np.linalg.norm(quat) < 1e-9:
        raise InvalidInputError(
            "--quaternion", args.quaternion, "a non-zero quaternion qx,qy,qz,qw"
        )
    if not 0.0 < args.step <= 1.0:
        raise InvalidInputError("--step", args.step, "a sweep step in (0, 1] rad")
    torso = _torso(robot, args.torso)
    T = make_transform(p, quat_xyzw_to_matrix(quat / np.linalg.norm(quat)))
    backend = {"analytic": robot.ik_backend, "ikfast": "ikfast"}[args.backend]
    res = make_solver(backend, kin, args.step).solve(T[None], torso)
    q = res.q
    if q.shape[0]:  # keep only rows that reproduce the pose (they all should)
        Tq = kin.fk(torso, q)
        ok = (np.linalg.norm(Tq[:, :3, 3] - p, axis=1) < 1e-6) & (
            rotation_angle(Tq[:, :3, :3], T[:3, :3]) < 1e-6
        )
        q = q[ok]
    _print({"solutions": [[float(v) for v in row] for row in q]}, args.json)
    return 0


# ---------------------------------------------------------------------------- tasks / rooms


def cmd_tasks_list(args: argparse.Namespace) -> int:
    from taskcentric.tasks import list_tasks, load_task

    rows = []
    for name in list_tasks():
        t = load_task(name)
        rows.append(
            {
                "name": name,
                "title": t.title,
                "goals": t.n_goals,
                "frames": sorted(set(t.frames)),
                "arm": t.arm,
            }
        )
    if args.json:
        print(json.dumps(rows))
    else:
        w = max(len(r["name"]) for r in rows)
        for r in rows:
            print(
                f"{r['name']:<{w}}  {r['goals']:>2} goals  {r['title']}  ({', '.join(r['frames'])})"
            )
    return 0


def cmd_tasks_show(args: argparse.Namespace) -> int:
    from taskcentric.tasks import load_task

    t = load_task(args.task)
    print(
        json.dumps(
            {
                "name": t.name,
                "title": t.title,
                "arm": t.arm,
                "description": t.description,
                "goals": [
                    {
                        "frame": g.frame,
                        "position": list(g.position),
                        "quaternion_xyzw": list(g.quaternion_xyzw),
                    }
                    for g in t.goals
                ],
                "weights": list(t.weights),
                "constraints": {k: {"bounds": list(v["bounds"])} for k, v in t.constraints.items()},
            },
            indent=2,
        )
    )
    return 0


def cmd_rooms_list(args: argparse.Namespace) -> int:
    from taskcentric.models.room import list_rooms, load_room

    for name in list_rooms():
        print(f"{name:<14} {load_room(name).description}")
    return 0


# ---------------------------------------------------------------------------- scene


def _scene_from_args(args: argparse.Namespace, variant: str):
    from taskcentric.models.scene import Scene

    room = args.env_file or args.env
    person = args.person_file or args.person
    return Scene(room, person, args.robot, variant=variant)


def _base_values(args: argparse.Namespace, scene) -> dict[str, float]:
    vals: dict[str, float] = {}
    if args.base is not None:
        x, y, th = _floats(args.base, 3, "--base")
        vals.update(base_x=x, base_y=y, base_theta=th)
    else:  # beside the person, facing them
        head = scene.world_T_frame("head")[:3, 3]
        side = 1.0 if scene.room.person_support == "wheelchair" else -1.0
        vals.update(
            base_x=float(head[0]) + 0.35, base_y=side * 0.85, base_theta=float(-side * np.pi / 2)
        )
    if args.torso is not None:
        vals["torso"] = _torso(scene.robot, args.torso)
    for item in args.set or []:
        if "=" not in item:
            raise InvalidInputError("--set", item, "NAME=VALUE, e.g. bed/head_rest=0.6")
        k, v = item.split("=", 1)
        try:
            vals[k] = float(v)
        except ValueError:
            raise InvalidInputError(f"--set {k}", v, "a number") from None
    return vals


def cmd_scene_render(args: argparse.Namespace) -> int:
    from taskcentric.models.render import render_scene
    from taskcentric.tasks import load_task

    scene = _scene_from_args(args, args.variant)
    task = load_task(args.task_file or args.task) if (args.task or args.task_file) else None
    scene.configure(_base_values(args, scene), arm=task.arm if task else None)
    goals = scene.goals_world(task) if task else None
    title = f"{scene.room.name}: {task.title}" if task else scene.room.name
    render_scene(
        scene, args.out, goals_world=goals, width=args.width, height=args.height, title=title
    )
    print(f"wrote {args.out}")
    return 0


def cmd_scene_info(args: argparse.Namespace) -> int:
    scene = _scene_from_args(args, args.variant)
    rows = [
        {
            "name": p.name,
            "role": p.role,
            "bounds": list(p.bounds),
            "default": p.default,
            "sigma": p.sigma,
            "values": list(p.values),
        }
        for p in scene.parameters.values()
    ]
    out = {
        "room": scene.room.name,
        "variant": scene.variant,
        "nq": int(scene.model.nq),
        "ngeom": int(scene.model.ngeom),
        "parameters": rows,
    }
    print(json.dumps(out, indent=None if args.json else 2))
    return 0


# ---------------------------------------------------------------------------- parser


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="taskcentric", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"taskcentric {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    fk = sub.add_parser("fk", help="gripper tool frame pose in base_link for joint values")
    fk.add_argument("--arm", choices=ARMS, default="left")
    fk.add_argument("--torso", type=float, default=0.0, help="torso height [m]")
    fk.add_argument("--q", required=True, help="7 joint values q1,...,q7 [rad]")
    fk.add_argument("--robot", default="pr2", help="robot name or file")
    fk.add_argument("--json", action="store_true")
    fk.set_defaults(func=cmd_fk)

    ik = sub.add_parser("ik", help="every IK solution within the soft limits")
    ik.add_argument("--arm", choices=ARMS, default="left")
    ik.add_argument("--torso", type=float, default=0.0, help="torso height [m]")
    ik.add_argument("--position", required=True, help="x,y,z in base_link [m]")
    ik.add_argument("--quaternion", required=True, help="qx,qy,qz,qw")
    ik.add_argument("--backend", choices=("analytic", "ikfast"), default="analytic")
    ik.add_argument("--step", type=float, default=0.1, help="redundant-joint sweep step [rad]")
    ik.add_argument("--robot", default="pr2", help="robot name or file")
    ik.add_argument("--json", action="store_true")
    ik.set_defaults(func=cmd_ik)

    tasks = sub.add_parser("tasks", help="the task library")
    tsub = tasks.add_subparsers(dest="tasks_command", required=True, parser_class=_Parser)
    tl = tsub.add_parser("list", help="list the built-in tasks")
    tl.add_argument("--json", action="store_true")
    tl.set_defaults(func=cmd_tasks_list)
    ts = tsub.add_parser("show", help="one task's goals (converted to taskcentric frames)")
    ts.add_argument("task", help="task name or task file")
    ts.set_defaults(func=cmd_tasks_show)

    rooms = sub.add_parser("rooms", help="the built-in rooms")
    rsub = rooms.add_subparsers(dest="rooms_command", required=True, parser_class=_Parser)
    rsub.add_parser("list").set_defaults(func=cmd_rooms_list)

    scene = sub.add_parser("scene", help="compose and look at a scene")
    ssub = scene.add_subparsers(dest="scene_command", required=True, parser_class=_Parser)

    def scene_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--env", default="bed", help="room name (bed, bed_no_wall, wheelchair)")
        sp.add_argument("--env-file", help="a room file instead of --env")
        sp.add_argument("--person", default="male_50th", help="person name")
        sp.add_argument("--person-file", help="a person file instead of --person")
        sp.add_argument("--robot", default="pr2", help="robot name or file")
        sp.add_argument("--variant", choices=("optimization", "exact"), default="exact")

    sr = ssub.add_parser("render", help="render the scene offscreen to a PNG")
    scene_args(sr)
    sr.add_argument("--task", help="draw this task's goal poses")
    sr.add_argument("--task-file", help="a task file instead of --task")
    sr.add_argument("--base", help="robot base x,y,theta [m, m, rad]")
    sr.add_argument("--torso", type=float)
    sr.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="any scene parameter, e.g. bed/head_rest=0.7",
    )
    sr.add_argument("--width", type=int, default=1200)
    sr.add_argument("--height", type=int, default=900)
    sr.add_argument("--out", required=True, help="PNG file to write")
    sr.set_defaults(func=cmd_scene_render)

    si = ssub.add_parser("info", help="the scene's parameter map")
    scene_args(si)
    si.add_argument("--json", action="store_true")
    si.set_defaults(func=cmd_scene_info)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except TaskcentricError as e:
        print(f"taskcentric: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("taskcentric: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
