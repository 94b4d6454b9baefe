"""The ``taskcentric`` command: one entry point with subcommands.

User mistakes (unknown names, bad values, unreadable files) end with exit code
2 and one line naming the input, what is wrong and what would be valid. Every
argument is checked before the work starts (:mod:`taskcentric.cli_args`), so a
search never runs for a minute and then fails on a flag. Exit codes: 0 done,
1 a sweep with failed samples or a dressing plan that is not feasible, 2 a mistake in
the input or an unwritable output,
3 an internal error (a bug), 130 interrupted, 141 stdout closed early (``| head``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from taskcentric import __version__  # noqa: E402
from taskcentric import cli_args as ca  # noqa: E402
from taskcentric.errors import InvalidInputError, ModelFileError, TaskcentricError  # noqa: E402
from taskcentric.evaluation.methods import METHODS  # noqa: E402
from taskcentric.toc import EFFORT_NAMES, ROBUST_SAMPLES, TOC_METHODS  # noqa: E402

ARMS = ("left", "right")
SEED_HELP = f"random seed, a whole number in [0, {ca.SEED_MAX}] (default 0)"


class _Default:
    """A flag's default, wrapped so argparse can tell "not given" from "given the default
    value": its mutually exclusive groups test ``value is not default``, which misses
    ``--workers 1`` (a cached int) and ``--person male_50th`` given in-process."""

    def __init__(self, value: object) -> None:
        self.value = value

    def __repr__(self) -> str:
        return repr(self.value)


class _Parser(argparse.ArgumentParser):
    """argparse that reports a mistake on one line (with the valid choices) and exits 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> object:  # type: ignore[override]
        value = super()._get_values(action, arg_strings)
        if action.nargs is None and isinstance(value, list) and not value:
            # argparse drops a value of '--' and hands the flag an empty list
            flag = "/".join(action.option_strings) or action.dest
            self.error(f"argument {flag}: '--' is not a value")
        return value

    def parse_known_args(self, args=None, namespace=None):  # type: ignore[override]
        wrapped = []
        for group in self._mutually_exclusive_groups:
            for action in group._group_actions:
                if action.default is not None and not isinstance(action.default, _Default):
                    action.default = _Default(action.default)
                    wrapped.append(action)
        try:
            ns, extras = super().parse_known_args(args, namespace)
        finally:
            for action in wrapped:
                action.default = action.default.value
        for key, value in vars(ns).items():
            if isinstance(value, _Default):
                setattr(ns, key, value.value)
        return ns, extras


def _floats(text: str, n: int, name: str) -> np.ndarray:
    return np.array(ca.floats(text, n, name))


def _torso(robot, value: float) -> float:
    lo, hi = robot.torso.hard or (-np.inf, np.inf)
    if not lo <= value <= hi:
        raise InvalidInputError("--torso", value, f"a torso height in [{lo}, {hi}] m")
    return value


def _robot(name: str):
    from taskcentric.models.robot import load_robot

    try:
        return load_robot(name)
    except TaskcentricError as e:
        raise ca.relabel(e, {"--robot": name}) from None


def _task(args: argparse.Namespace):
    """The task of ``--task`` or ``--task-file``; an unknown name names the flag."""
    from taskcentric.tasks import load_task

    try:
        return load_task(args.task_file or args.task)
    except TaskcentricError as e:
        raise ca.relabel(e, {"--task": args.task}) from None


def _scene(room: str, person: str, robot: str = "pr2", variant: str = "optimization", *,
           room_flag: str = "--env"):
    """The scene of user-named files; an unknown name names its flag, MuJoCo's
    compiler errors name the files."""
    import mujoco

    from taskcentric.models.scene import Scene

    try:
        return Scene(room, person, robot, variant=variant)  # type: ignore[arg-type]
    except TaskcentricError as e:
        raise ca.relabel(e, {room_flag: room, "--person": person, "--robot": robot}) from None
    except (ValueError, mujoco.FatalError) as e:  # raised by MjSpec.compile
        why = " ".join(str(e).split())
        raise ModelFileError(
            f"{room} + {person} + {robot}", f"MuJoCo cannot build this scene: {why}"
        ) from None


def _print(obj: object, as_json: bool) -> None:
    if as_json:
        print(json.dumps(obj))
    else:
        for k, v in obj.items():  # type: ignore[union-attr]
            print(f"{k}: {v}")


# ---------------------------------------------------------------------------- fk / ik


def cmd_fk(args: argparse.Namespace) -> int:
    from taskcentric.models.robot import ArmKinematics
    from taskcentric.spatial import matrix_to_quat_xyzw

    robot = _robot(args.robot)
    kin = ArmKinematics(robot, args.arm)
    q = _floats(args.q, kin.n_joints, "--q")
    ca.check_joints(q, robot.arm(args.arm).joints)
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
    from taskcentric.models.robot import ArmKinematics
    from taskcentric.spatial import make_transform, quat_xyzw_to_matrix, rotation_angle

    robot = _robot(args.robot)
    kin = ArmKinematics(robot, args.arm)
    p = _floats(args.position, 3, "--position")
    quat = _floats(args.quaternion, 4, "--quaternion")
    if np.linalg.norm(quat) < 1e-9:
        raise InvalidInputError(
            "--quaternion", args.quaternion, "a non-zero quaternion qx,qy,qz,qw"
        )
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
    return _scene(args.env_file or args.env, args.person_file or args.person, args.robot,
                  variant)


def _base_values(args: argparse.Namespace, scene) -> dict[str, float]:
    vals: dict[str, float] = {}
    if args.base is not None:
        xyz = _floats(args.base, 3, "--base")
        for name, v in zip(("base_x", "base_y", "base_theta"), xyz):
            lo, hi = scene.parameters[name].bounds
            if not lo - 1e-9 <= v <= hi + 1e-9:
                unit = "rad" if name == "base_theta" else "m"
                hint = " (theta is in radians)" if name == "base_theta" else ""
                raise InvalidInputError(
                    f"--base {name.removeprefix('base_')}", float(v),
                    f"a value within the range of room {scene.room.name!r}, "
                    f"[{lo:.4g}, {hi:.4g}] {unit}{hint}"
                )
            vals[name] = float(v)
    else:  # beside the person, facing them
        head = scene.world_T_frame("head")[:3, 3]
        side = 1.0 if scene.room.person_support == "wheelchair" else -1.0
        vals.update(
            base_x=float(head[0]) + 0.35, base_y=side * 0.85, base_theta=float(-side * np.pi / 2)
        )
    if args.torso is not None:
        vals["torso"] = _torso(scene.robot, args.torso)
    given: set[str] = set()
    for item in args.set or []:
        if "=" not in item:
            raise InvalidInputError("--set", item, "NAME=VALUE, e.g. bed/head_rest=0.6")
        k, v = (t.strip() for t in item.split("=", 1))
        also = ("--set" if k in given else
                "--base" if k in ("base_x", "base_y", "base_theta") and args.base is not None else
                "--torso" if k == "torso" and args.torso is not None else None)
        if also:
            raise InvalidInputError("--set", item, f"{k} given once (it is also set by {also})")
        given.add(k)
        vals[k] = ca.parameter_value(scene, k, v)
    return vals


def cmd_scene_render(args: argparse.Namespace) -> int:
    from taskcentric.models.render import render_scene

    out = ca.png_path(args.out)
    task = _task(args) if (args.task or args.task_file) else None
    scene = _scene_from_args(args, args.variant)
    scene.configure(_base_values(args, scene), arm=task.arm if task else None)
    goals = scene.goals_world(task) if task else None
    title = f"{scene.room.name}: {task.title}" if task else scene.room.name
    render_scene(scene, out, goals_world=goals, width=args.width, height=args.height, title=title)
    print(f"wrote {out}")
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


def _out_dir(path: str, flag: str = "--out") -> Path:
    from taskcentric.fileio import output_dir

    return output_dir(path, flag)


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
    from taskcentric.toc.api import optimize
    from taskcentric.toc.result import write_result

    task = args.task_file or args.task
    env = args.env_file or args.env
    person = args.person_file or args.person
    spec = _task(args)  # the task, room, person and bounds before the search
    scene = _scene(env, person)
    exact = _scene(env, person, variant="exact")
    bounds = ca.parse_bounds(scene, args.bound, args.bound_deg, spec.constraints)
    out = _out_dir(args.out)
    bar = Progress(None, f"toc {args.task if not args.task_file else task}", enabled=not args.quiet)
    result = optimize(task, env, person=person, budget=args.budget, seed=args.seed,
                      max_configs=args.max_configs, arm=args.arm, bounds=bounds,
                      progress=lambda n, label: bar.update(n, label), scene=scene,
                      method=args.method, robust_samples=args.robust_samples,
                      error_model=args.error_model, effort=args.effort, exact_scene=exact)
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
    from taskcentric.fileio import atomic_write_text
    from taskcentric.toc.api import evaluate, optimize
    from taskcentric.toc.result import write_result

    envs = ca.name_list(args.envs, "--envs", what="a room", at_least=2,
                        example="bed,bed_no_wall")
    task = args.task_file or args.task
    person = args.person_file or args.person
    spec = _task(args)
    folders = {env: env.replace("/", "_").replace("\\", "_").removesuffix(".yaml")
               for env in envs}
    for env, folder in folders.items():
        twin = next((e for e, f in folders.items() if f == folder and e != env), None)
        if twin is not None or folder in ("", ".", ".."):
            raise InvalidInputError("--envs", args.envs, f"rooms with distinct names ({env!r} "
                                    f"and {twin!r} would share the folder {folder!r})"
                                    if twin else "room names or files")
    scenes = {env: (_scene(env, person, room_flag="--envs"),
                    _scene(env, person, variant="exact", room_flag="--envs")) for env in envs}
    out = _out_dir(args.out)
    rows = []
    for env in envs:
        scene, exact = scenes[env]
        result = optimize(task, env, person=person, budget=args.budget, seed=args.seed,
                          max_configs=args.max_configs, method=args.method, scene=scene,
                          exact_scene=exact)
        d = _out_dir(str(out / folders[env]))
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
    atomic_write_text(out / "compare.md", f"# {spec.name}: rooms compared\n\n{table}\n")
    atomic_write_text(out / "compare.json", json.dumps(rows, indent=2))
    print(table)
    return 0


def cmd_reproduce_chapter2(args: argparse.Namespace) -> int:
    from taskcentric.evaluation.study import render_report, run_study, study_pairs
    from taskcentric.models.room import load_room
    from taskcentric.progress import Progress
    from taskcentric.tasks import list_tasks

    envs = ca.name_list(args.envs, "--envs", what="a room", example="bed,wheelchair")
    tasks = (None if args.tasks is None else
             ca.name_list(args.tasks, "--tasks", choices=list_tasks(), what="a task"))
    methods = ca.name_list(args.methods, "--methods", choices=METHODS, what="a method")
    if "toc" not in methods:
        raise InvalidInputError("--methods", args.methods, "a list that includes toc")
    for env in envs:
        try:
            load_room(env)  # an unknown room names the valid ones
        except TaskcentricError as e:
            raise ca.relabel(e, {"--envs": env}) from None
    if not study_pairs(envs, tasks):
        raise InvalidInputError("--tasks", args.tasks, f"a task done in {', '.join(envs)} "
                                "(cleaning_legs is not a wheelchair task)")
    if args.report_only:
        res = render_report(args.out)
        print(f"wrote {res.out / 'results.csv'}, {res.out / 'pooled.json'}, "
              f"{res.out / 'report.md'} from {len(res.rows)} stored rows (nothing recomputed)")
        return 0
    _out_dir(args.out)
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


def cmd_reproduce_chapter3(args: argparse.Namespace) -> int:
    """The Chapter 3 study (taskcentric.bedside.study); exit 1 if a job raised."""
    import shlex

    from taskcentric.bedside.study import environment_note, rerender, run_study, study_summary
    from taskcentric.progress import Progress

    if args.report_only:
        rr = rerender(args.out)
        how = ("study.json reconstructed from the old report.md" if rr.reconstructed
               else "study.json read")
        print(f"wrote {rr.report} from the folder's CSVs, nothing recomputed ({how}"
              + (f"; not known, printed as '-': {', '.join(rr.unknown)}" if rr.unknown else "")
              + ")")
        return 0
    out = _out_dir(args.out)
    command = shlex.join(["taskcentric", "reproduce", "chapter3", "--budget", args.budget,
                          "--seed", str(args.seed), "--workers", str(args.workers), "--out",
                          args.out])
    print(f"taskcentric: chapter 3 study ({args.budget}) into {out}; {environment_note()}",
          file=sys.stderr)
    bar = Progress(None, "chapter 3 study")
    res = run_study(out, budget=args.budget, seed=args.seed, workers=args.workers,
                    progress=lambda d, n, note: bar.update(d, f"of {n} {note}"),
                    command=command)
    bar.close()
    print(study_summary(res))
    print(f"wrote {out / 'report.md'} and its tables and figures ({res.computed} runs "
          f"computed, {res.wall_seconds:.0f} s)")
    return 1 if res.errors else 0


def cmd_reproduce_chapter4(args: argparse.Namespace) -> int:
    """The Chapter 4 study (taskcentric.dressing.study)."""
    import shlex
    import time

    from taskcentric.dressing.study import run_study

    out = _out_dir(args.out)
    command = shlex.join(["taskcentric", "reproduce", "chapter4", "--budget", args.budget,
                          "--seed", str(args.seed), "--workers", str(args.workers), "--out",
                          args.out])
    t0 = time.perf_counter()

    def note(text: str) -> None:
        print(f"[{time.perf_counter() - t0:6.0f} s] {text}", file=sys.stderr, flush=True)

    res = run_study(out, budget=args.budget, seed=args.seed, workers=args.workers,
                    progress=note, command=command)
    for r in res.participants:
        print(f"{r['participant']:<14} {r['sleeves']:<11} plan {r['plan_seconds']:6.0f} s  "
              f"cloth {'success' if r['cloth_success'] else 'FAILED '}  execution "
              f"{100 * r['execution_success_rate']:5.1f} % of {r['trials']}")
    print(f"wrote {out / 'report.md'}, {out / 'participants.csv'}, {out / 'feasibility.json'}, "
          f"{out / 'fig_4_4.png'} ({res.wall_seconds:.0f} s)")
    return 0


# ---------------------------------------------------------------------------- parser


def _room_person_args(sp: argparse.ArgumentParser) -> None:
    room = sp.add_mutually_exclusive_group()
    room.add_argument("--env", default="bed", type=ca.path_arg,
                      help="room (bed, bed_fixed, bed_no_wall, wheelchair)")
    room.add_argument("--env-file", type=ca.path_arg, help="a room file instead of --env")
    who = sp.add_mutually_exclusive_group()
    who.add_argument("--person", default="male_50th", type=ca.path_arg,
                     help="built-in person (male_50th, ...)")
    who.add_argument("--person-file", type=ca.path_arg, help="a person file instead of --person")


def _task_args(sp: argparse.ArgumentParser, default: str | None, help: str) -> None:
    task = sp.add_mutually_exclusive_group()
    task.add_argument("--task", default=default, type=ca.path_arg, help=help)
    task.add_argument("--task-file", type=ca.path_arg, help="a task file instead of --task")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="taskcentric", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"taskcentric {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    fk = sub.add_parser("fk", help="gripper tool frame pose in base_link for joint values")
    fk.add_argument("--arm", choices=ARMS, default="left")
    fk.add_argument("--torso", type=ca.finite_arg, default=0.0, help="torso height [m]")
    fk.add_argument("--q", required=True, help="7 joint values q1,...,q7 [rad]")
    fk.add_argument("--robot", default="pr2", help="robot name or file")
    fk.add_argument("--json", action="store_true")
    fk.set_defaults(func=cmd_fk)

    ik = sub.add_parser("ik", help="every IK solution within the soft limits")
    ik.add_argument("--arm", choices=ARMS, default="left")
    ik.add_argument("--torso", type=ca.finite_arg, default=0.0, help="torso height [m]")
    ik.add_argument("--position", required=True, help="x,y,z in base_link [m]")
    ik.add_argument("--quaternion", required=True, help="qx,qy,qz,qw")
    ik.add_argument("--backend", choices=("analytic", "ikfast"), default="analytic")
    ik.add_argument("--step", type=ca.float_in(0.001, 1.0, "a sweep step [rad]"), default=0.1,
                    help="redundant-joint sweep step [rad], 0.001..1")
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
    _task_args(sr, None, "draw this task's goal poses")
    sr.add_argument("--base", help="robot base x,y,theta [m, m, rad]")
    sr.add_argument("--torso", type=ca.finite_arg, help="torso height [m]")
    sr.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="any scene parameter, e.g. bed/head_rest=0.7",
    )
    sr.add_argument("--width", type=ca.pixels_arg, default=1200, help="16..4096 pixels")
    sr.add_argument("--height", type=ca.pixels_arg, default=900, help="16..4096 pixels")
    sr.add_argument("--out", required=True, help="PNG file to write (ends in .png)")
    sr.set_defaults(func=cmd_scene_render)

    toc = sub.add_parser("toc", help="task-centric optimization of configurations")
    tsub2 = toc.add_subparsers(dest="toc_command", required=True, parser_class=_Parser)

    def task_args(sp: argparse.ArgumentParser) -> None:
        _task_args(sp, "wiping_mouth", "built-in task name")
        _room_person_args(sp)
        sp.add_argument("--budget", choices=("quick", "paper"), default="paper")
        sp.add_argument("--max-configs", type=ca.max_configs_arg, default=2, help="1 or 2")
        sp.add_argument("--seed", type=ca.seed_arg, default=0, help=SEED_HELP)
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
    to.add_argument("--robust-samples", type=ca.robust_samples_arg, default=ROBUST_SAMPLES,
                    metavar="K",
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
    to.add_argument("--out", required=True, type=ca.path_arg,
                    help="directory for result.json and figures")
    to.set_defaults(func=cmd_toc_optimize)

    te = tsub2.add_parser("evaluate", help="Monte Carlo success of a result")
    te.add_argument("--result", required=True, type=ca.path_arg, help="a result.json")
    te.add_argument("--trials", type=ca.trials_arg, default=200, help="1..1000000")
    te.add_argument("--seed", type=ca.seed_arg, default=0, help=SEED_HELP)
    te.add_argument("--error-model", choices=("dissertation", "original_code"),
                    default="dissertation",
                    help="the error model as the dissertation states it (default), or as the "
                         "original's code ran it (no base error, wheelchair yaw 2.5 deg)")
    te.add_argument("--json", action="store_true")
    te.set_defaults(func=cmd_toc_evaluate)

    tc = tsub2.add_parser("compare", help="one task optimized in several rooms, side by side")
    task_args(tc)
    tc.add_argument("--envs", default="bed,bed_no_wall", help="rooms, comma separated")
    tc.add_argument("--trials", type=ca.trials_arg, default=200, help="1..1000000")
    tc.add_argument("--out", required=True, type=ca.path_arg, help="directory for the results")
    tc.set_defaults(func=cmd_toc_compare)

    try:  # the offline sweep and lookup (toc build, toc query)
        from taskcentric.toc import cli_sweep
    except ImportError:  # pragma: no cover - only while the module is being written
        cli_sweep = None
    if cli_sweep is not None:
        cli_sweep.add_build_parser(tsub2)
        cli_sweep.add_query_parser(tsub2)

    from taskcentric.bedside import cli as bedside_cli

    bedside_cli.add_parser(sub)

    from taskcentric.dressing import cli as dressing_cli

    dressing_cli.add_parser(sub)

    rep = sub.add_parser("reproduce", help="reproduce a study of the dissertation")
    rsub2 = rep.add_subparsers(dest="reproduce_command", required=True, parser_class=_Parser)
    c2 = rsub2.add_parser("chapter2", help="TOC vs IK solver vs capability maps, Monte Carlo")
    c2.add_argument("--budget", choices=("quick", "paper"), default="paper",
                    help="search budget of every method (default: paper, the original's)")
    c2.add_argument("--tasks", help="comma-separated tasks (default: the dissertation's)")
    c2.add_argument("--envs", default="bed,wheelchair", help="comma-separated rooms")
    c2.add_argument("--methods", default=",".join(METHODS),
                    help=f"comma-separated methods, toc among them (default: {','.join(METHODS)})")
    c2.add_argument("--trials", type=ca.trials_arg, default=200,
                    help="Monte Carlo trials per method (1..1000000)")
    c2.add_argument("--seed", type=ca.seed_arg, default=0, help=SEED_HELP)
    where = c2.add_mutually_exclusive_group()
    where.add_argument("--workers", type=ca.workers_arg, default=1,
                       help="local worker processes (1..256)")
    where.add_argument("--scheduler", type=ca.path_arg, help="a Dask scheduler, tcp://HOST:PORT")
    c2.add_argument("--report-only", action="store_true",
                    help="write the folder's report.md again from its stored results "
                         "(nothing recomputed; the other flags are ignored)")
    c2.add_argument("--out", required=True, type=ca.path_arg, help="directory for the study")
    c2.set_defaults(func=cmd_reproduce_chapter2)
    c3 = rsub2.add_parser("chapter3", help="the bedside system: head estimation, mannequin "
                          "study (Tables 3.1/3.2), randomized trials, home study, faults")
    c3.add_argument("--budget", choices=("quick", "paper"), default="paper",
                    help="paper (default): the dissertation's trials, >= 100 randomized trials "
                         "per cell, 9-sample robust lookups; quick: a CI-sized run")
    c3.add_argument("--seed", type=ca.seed_arg, default=0, help=SEED_HELP)
    c3.add_argument("--workers", type=ca.workers_arg, default=1,
                    help="local worker processes (1..256)")
    c3.add_argument("--report-only", action="store_true",
                    help="write the folder's report.md again from its stored results "
                         "(nothing recomputed; the other flags are ignored)")
    c3.add_argument("--out", required=True, type=ca.path_arg, help="directory for the study")
    c3.set_defaults(func=cmd_reproduce_chapter3)
    c4 = rsub2.add_parser("chapter4", help="TOORAD: Fig. 4.4, the feasibility space, a plan, "
                          "its cloth simulation and its execution with arm motion for every "
                          "built-in participant")
    c4.add_argument("--budget", choices=("quick", "paper"), default="paper",
                    help="paper (default): the full Fig. 4.4 grid, every built-in participant, "
                         "20 trials each; quick: a CI-sized run")
    c4.add_argument("--seed", type=ca.seed_arg, default=0, help=SEED_HELP)
    c4.add_argument("--workers", type=ca.workers_arg, default=1,
                    help="local worker processes (1..256)")
    c4.add_argument("--out", required=True, type=ca.path_arg, help="directory for the study")
    c4.set_defaults(func=cmd_reproduce_chapter4)

    si = ssub.add_parser("info", help="the scene's parameter map")
    scene_args(si)
    si.add_argument("--json", action="store_true")
    si.set_defaults(func=cmd_scene_info)

    sch = sub.add_parser("schema", help="JSON Schemas of the file formats, for editors")
    schsub = sch.add_subparsers(dest="schema_command", required=True, parser_class=_Parser)
    se = schsub.add_parser("export", help="write <format>.schema.json for every file format")
    se.add_argument("--out", required=True, help="directory to write the schemas into")
    se.set_defaults(func=cmd_schema_export)
    return p


def cmd_schema_export(args: argparse.Namespace) -> int:
    from taskcentric.schemas import export_json_schemas

    paths = export_json_schemas(args.out)
    print(f"wrote {len(paths)} JSON Schemas to {args.out}: "
          + ", ".join(p.name for p in paths))
    return 0


def _one_line(text: str, limit: int = 400) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _os_error(e: OSError) -> str:
    """An OSError as ``path: why`` (or ``why`` when it names no path)."""
    why = e.strerror or str(e) or type(e).__name__
    if e.filename is None:
        return why
    where = os.fsdecode(e.filename)
    if e.filename2 is not None:
        where += f" -> {os.fsdecode(e.filename2)}"
    return f"{where}: {why}"


def _stdout_to_devnull() -> None:
    """After a broken pipe: let the interpreter's last flush of stdout go nowhere."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # stdout without a file descriptor
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns the exit code (see the module docstring)."""
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as e:  # a bad argument (exit 2), --help or --version (0)
            return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe is found here, not at the interpreter's exit
        return code
    except BrokenPipeError:  # stdout piped into `head`, which has stopped reading
        _stdout_to_devnull()
        return 141  # 128 + SIGPIPE, as a shell reports a process killed by a closed pipe
    except TaskcentricError as e:
        print(f"taskcentric: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except OSError as e:  # reading or writing a file: no permission, no folder, disk full
        print(f"taskcentric: error: {_one_line(_os_error(e))}", file=sys.stderr)
        return 2
    except RecursionError:
        print("taskcentric: error: the input is nested too deeply to process", file=sys.stderr)
        return 2
    except MemoryError as e:
        print(f"taskcentric: error: out of memory ({_one_line(e) or 'MemoryError'}); the input "
              "asks for more than this machine has", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("taskcentric: interrupted", file=sys.stderr)
        return 130
    except Exception as e:
        if os.environ.get("TASKCENTRIC_DEBUG"):
            raise
        print(f"taskcentric: internal error: {type(e).__name__}: {_one_line(e)} \u2014 this is "
              "a bug, please report it; set TASKCENTRIC_DEBUG=1 to see the traceback",
              file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
