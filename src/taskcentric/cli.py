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
from taskcentric.evaluation.methods import METHODS  # noqa: E402
from taskcentric.toc import EFFORT_NAMES, ROBUST_SAMPLES, TOC_METHODS  # noqa: E402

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


# ---------------------------------------------------------------------------- toc


def _parse_bounds(items: list[str] | None, degrees: bool) -> dict[str, tuple[float, float]]:
    out: dict[str, tuple[float, float]] = {}
    flag = "--bound-deg" if degrees else "--bound"
    for item in items or []:
        if "=" not in item:
            raise InvalidInputError(flag, item, "NAME=LO,HI, e.g. bed/head_rest=55,75 (degrees)"
                                    if degrees else "NAME=LO,HI, e.g. base_y=-1.7,0")
        name, rng = item.split("=", 1)
        lo, hi = _floats(rng, 2, f"{flag} {name}")
        if lo > hi:
            raise InvalidInputError(f"{flag} {name}", rng, "LO <= HI")
        out[name] = (float(np.radians(lo)), float(np.radians(hi))) if degrees else (lo, hi)
    return out


def _out_dir(path: str):
    from pathlib import Path

    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InvalidInputError("--out", path, "a directory (it exists as a file)")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _describe(c: dict) -> str:
    b = c["base"]
    text = (f"base x {b['x']:+.3f} m, y {b['y']:+.3f} m, theta {np.degrees(b['theta']):+.1f} deg, "
            f"torso {c['torso']:.3f} m")
    if c.get("bed"):
        bed = c["bed"]
        text += f", bed height {bed['height']:.3f} m, head rest {bed['head_rest_deg']:.1f} deg"
    return text


def cmd_toc_optimize(args: argparse.Namespace) -> int:
    from taskcentric.progress import Progress
    from taskcentric.toc.api import make_scene, optimize
    from taskcentric.toc.result import write_result

    if args.max_configs not in (1, 2):
        raise InvalidInputError("--max-configs", args.max_configs, "1 or 2")
    if args.robust_samples < 2:
        raise InvalidInputError("--robust-samples", args.robust_samples,
                                "a number of draws >= 2")
    out = _out_dir(args.out)
    bounds = {**_parse_bounds(args.bound, False), **_parse_bounds(args.bound_deg, True)}
    task = args.task_file or args.task
    env = args.env_file or args.env
    person = args.person_file or args.person
    scene = make_scene(env, person)  # validates the room and person before the search
    bar = Progress(None, f"toc {args.task if not args.task_file else task}", enabled=not args.quiet)
    result = optimize(task, env, person=person, budget=args.budget, seed=args.seed,
                      max_configs=args.max_configs, arm=args.arm, bounds=bounds,
                      progress=lambda n, label: bar.update(n, label), scene=scene,
                      method=args.method, robust_samples=args.robust_samples,
                      error_model=args.error_model, effort=args.effort)
    bar.close()
    write_result(out / "result.json", result)
    print(f"{result['task']} in {result['env']}: score {result['score']:.4f}, reachability "
          f"{result['reachability']:.3f}, manipulability {result['manipulability']:.3f} "
          f"({result['evaluations']} evaluations, {result['seconds']:.1f} s, seed {args.seed})")
    print(result["reason"])
    for i, c in enumerate(result["configs"]):
        print(f"  config {i + 1}: {_describe(c)}")
    if not args.no_figures:
        _toc_figures(result, out, args)
    print(f"wrote {out / 'result.json'}" + ("" if args.no_figures else
                                            f", {out / 'configs.png'}, {out / 'score_map.png'}"))
    return 0


def _toc_figures(result: dict, out, args: argparse.Namespace) -> None:
    from taskcentric.tasks import load_task
    from taskcentric.toc import figures
    from taskcentric.toc.api import make_scene
    from taskcentric.toc.result import config_from_json
    from taskcentric.toc.scoring import TocScorer

    task = load_task(result["task_source"])
    configs = [config_from_json(c) for c in result["configs"]]
    exact = make_scene(result["env_source"], result["person"], variant="exact")
    reached = [pc["reached"] for pc in result.get("per_config", [])]
    used = reached[: len(configs)] if len(reached) >= len(configs) else None
    figures.render_configs_png(exact, task, configs, out / "configs.png", reached=used)
    opt = make_scene(result["env_source"], result["person"])
    scorer = TocScorer(opt, task, arm=result.get("arm"))
    lo_x, hi_x = opt.parameters["base_x"].bounds
    lo_y, hi_y = opt.parameters["base_y"].bounds
    step = 0.1 if args.budget == "quick" else 0.05
    smap = figures.score_map(scorer, configs[0], x_range=(lo_x, hi_x), y_range=(lo_y, hi_y),
                             step=step, thetas=8 if args.budget == "quick" else 16)
    figures.score_map_png(smap, exact, task, out / "score_map.png", configs=configs)


def cmd_toc_evaluate(args: argparse.Namespace) -> int:
    from taskcentric.progress import Progress
    from taskcentric.toc.api import evaluate
    from taskcentric.toc.result import read_result

    result = read_result(args.result)
    bar = Progress(args.trials, "monte carlo", enabled=not args.json)
    mc = evaluate(result, trials=args.trials, seed=args.seed, progress=bar.update,
                  error_model=args.error_model)
    bar.close()
    _print(mc.summary(), args.json)
    if not args.json:
        print(success_sentence(mc, result, args.error_model))
    return 0


def success_sentence(mc, result: dict, error_model: str) -> str:
    """What a Monte Carlo success rate means, in one line."""
    from taskcentric.toc.api import make_scene
    from taskcentric.toc.montecarlo import ERROR_MODELS, error_sigmas

    scene = make_scene(result.get("env_source", result["env"]), result.get("person", "male_50th"))
    model = ERROR_MODELS[error_model]
    sig_person, sig_base = error_sigmas(scene, **model)
    person = []
    for name, sig in sig_person.items():
        what = name.split("/")[-1].replace("offset_", "")
        person.append(f"{what} {np.degrees(sig):.1f} deg" if "yaw" in name
                      else f"{what} {100 * sig:.1f} cm")
    base = (f"the base off by {100 * sig_base[0]:.0f} cm / {np.degrees(sig_base[2]):.0f} deg "
            "(1 sigma) at each configuration" if model["base_error"]
            else "no base error (as the original's code)")
    n = len(result["configs"])
    return (f"{100 * mc.success_rate:.1f} % of {mc.trials} trials reach every goal of "
            f"{result['task']} from the {n} chosen configuration{'s' if n > 1 else ''}, with the "
            f"person off where they were estimated by {', '.join(person) or 'nothing'} (1 sigma) "
            f"and {base}; on average {100 * mc.accuracy_mean:.1f} % of the goals are reached.")


def cmd_toc_compare(args: argparse.Namespace) -> int:
    """The design application (dissertation 2.5.1): one task optimized in several rooms."""
    from taskcentric.toc.api import evaluate, optimize
    from taskcentric.toc.result import write_result

    out = _out_dir(args.out)
    envs = [e for e in args.envs.split(",") if e]
    if len(envs) < 2:
        raise InvalidInputError("--envs", args.envs, "two or more rooms, comma separated")
    rows = []
    for env in envs:
        result = optimize(args.task_file or args.task, env, person=args.person_file or args.person,
                          budget=args.budget, seed=args.seed, max_configs=args.max_configs,
                          method=args.method)
        d = _out_dir(str(out / env.replace("/", "_").removesuffix(".yaml")))
        write_result(d / "result.json", result)
        mc = evaluate(result, trials=args.trials, seed=args.seed)
        rows.append({"env": result["env"], "n_configs": result["n_configs"],
                     "score": result["score"], "reachability": result["reachability"],
                     "manipulability": result["manipulability"], **mc.summary(),
                     "configs": result["configs"], "seconds": result["seconds"]})
    lines = ["| room | configs | score | reach | manip | MC success | MC accuracy |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['env']} | {r['n_configs']} | {r['score']:.4f} | "
                     f"{r['reachability']:.3f} | {r['manipulability']:.3f} | "
                     f"{100 * r['success_rate']:.1f} % | {100 * r['accuracy_mean']:.1f} % |")
    table = "\n".join(lines)
    (out / "compare.md").write_text(f"# {args.task}: rooms compared\n\n{table}\n")
    (out / "compare.json").write_text(json.dumps(rows, indent=2))
    print(table)
    return 0


def cmd_reproduce_chapter2(args: argparse.Namespace) -> int:
    from taskcentric.evaluation.study import run_study
    from taskcentric.progress import Progress

    envs = [e for e in args.envs.split(",") if e]
    tasks = [t for t in args.tasks.split(",") if t] if args.tasks else None
    methods = [m for m in args.methods.split(",") if m]
    if args.workers < 1:
        raise InvalidInputError("--workers", args.workers, "1 or more")
    bar = Progress(None, "chapter 2 study")
    res = run_study(args.out, envs=envs, tasks=tasks, methods=methods, budget=args.budget,
                    trials=args.trials, seed=args.seed, workers=args.workers,
                    scheduler=args.scheduler,
                    progress=lambda d, n, note: bar.update(d, f"of {n} {note}"))
    bar.close()
    for m, p in res.pooled.items():
        pv = "" if p["p_value_vs_toc"] is None else f", p vs TOC {p['p_value_vs_toc']:.2g}"
        print(f"{m:<26} success {100 * p['success_rate']:5.1f} % over {p['pairs']} pairs{pv}")
    print(f"wrote {res.out / 'results.csv'}, {res.out / 'report.md'}")
    return 0


# ---------------------------------------------------------------------------- parser


def _room_person_args(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--env", default="bed", help="room (bed, bed_fixed, bed_no_wall, wheelchair)")
    sp.add_argument("--env-file", help="a room file instead of --env")
    sp.add_argument("--person", default="male_50th", help="built-in person (male_50th, ...)")
    sp.add_argument("--person-file", help="a person file instead of --person")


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
        _room_person_args(sp)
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

    toc = sub.add_parser("toc", help="task-centric optimization of configurations")
    tsub2 = toc.add_subparsers(dest="toc_command", required=True, parser_class=_Parser)

    def task_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--task", default="wiping_mouth", help="built-in task name")
        sp.add_argument("--task-file", help="a task file instead of --task")
        _room_person_args(sp)
        sp.add_argument("--budget", choices=("quick", "paper"), default="paper")
        sp.add_argument("--max-configs", type=int, default=2, help="1 or 2")
        sp.add_argument("--seed", type=int, default=0)
        sp.add_argument("--method", choices=TOC_METHODS, default=TOC_METHODS[0],
                        help="toc_robust (default): chosen for success under the room's error "
                             "model on the exact models; toc: the dissertation's objective alone")

    to = tsub2.add_parser("optimize", help="choose one or two configurations for a task")
    task_args(to)
    to.add_argument("--arm", choices=ARMS, help="default: the task's arm")
    to.add_argument("--bound", action="append", metavar="NAME=LO,HI",
                    help="narrow a parameter's bounds [m, rad], e.g. base_y=-1.7,0")
    to.add_argument("--bound-deg", action="append", metavar="NAME=LO,HI",
                    help="the same in degrees, e.g. bed/head_rest=55,75")
    to.add_argument("--robust-samples", type=int, default=ROBUST_SAMPLES, metavar="K",
                    help="toc_robust: draws of the error model that screen and refine the "
                         f"candidates (default {ROBUST_SAMPLES}; the choice among the finalists "
                         "is made on 128 held-out draws)")
    to.add_argument("--error-model", choices=("dissertation", "original_code"),
                    default="dissertation",
                    help="toc_robust: the error model to hold under (default: as the "
                         "dissertation states it)")
    to.add_argument("--effort", choices=EFFORT_NAMES, default=EFFORT_NAMES[0],
                    help="toc_robust: refinement effort; thorough runs about 2.5x longer on "
                         "hard tasks and lifts some of them (see the README)")
    to.add_argument("--no-figures", action="store_true", help="skip configs.png/score_map.png")
    to.add_argument("--quiet", action="store_true", help="no progress line")
    to.add_argument("--out", required=True, help="directory for result.json and figures")
    to.set_defaults(func=cmd_toc_optimize)

    te = tsub2.add_parser("evaluate", help="Monte Carlo success of a result")
    te.add_argument("--result", required=True, help="a result.json")
    te.add_argument("--trials", type=int, default=200)
    te.add_argument("--seed", type=int, default=0)
    te.add_argument("--error-model", choices=("dissertation", "original_code"),
                    default="dissertation",
                    help="the error model as the dissertation states it (default), or as the "
                         "original's code ran it (no base error, wheelchair yaw 2.5 deg)")
    te.add_argument("--json", action="store_true")
    te.set_defaults(func=cmd_toc_evaluate)

    tc = tsub2.add_parser("compare", help="one task optimized in several rooms, side by side")
    task_args(tc)
    tc.add_argument("--envs", default="bed,bed_no_wall", help="rooms, comma separated")
    tc.add_argument("--trials", type=int, default=200)
    tc.add_argument("--out", required=True)
    tc.set_defaults(func=cmd_toc_compare)

    try:  # the offline sweep and lookup (toc build, toc query)
        from taskcentric.toc import cli_sweep
    except ImportError:  # pragma: no cover - only while the module is being written
        cli_sweep = None
    if cli_sweep is not None:
        cli_sweep.add_build_parser(tsub2)
        cli_sweep.add_query_parser(tsub2)

    rep = sub.add_parser("reproduce", help="reproduce a study of the dissertation")
    rsub2 = rep.add_subparsers(dest="reproduce_command", required=True, parser_class=_Parser)
    c2 = rsub2.add_parser("chapter2", help="TOC vs IK solver vs capability maps, Monte Carlo")
    c2.add_argument("--budget", choices=("quick", "paper"), default="paper",
                    help="search budget of every method (default: paper, the original's)")
    c2.add_argument("--tasks", help="comma-separated tasks (default: the dissertation's)")
    c2.add_argument("--envs", default="bed,wheelchair", help="comma-separated rooms")
    c2.add_argument("--methods", default=",".join(METHODS),
                    help=f"comma-separated methods, toc among them (default: {','.join(METHODS)})")
    c2.add_argument("--trials", type=int, default=200, help="Monte Carlo trials per method")
    c2.add_argument("--seed", type=int, default=0)
    c2.add_argument("--workers", type=int, default=1, help="local worker processes")
    c2.add_argument("--scheduler", help="a Dask scheduler, tcp://HOST:PORT")
    c2.add_argument("--out", required=True)
    c2.set_defaults(func=cmd_reproduce_chapter2)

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
