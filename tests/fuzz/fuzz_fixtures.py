"""Valid inputs the fuzz cases start from: built-in files, a result, lookups, a store.

Results and lookups are made through the package's own writers
(``config_to_json``, ``ResultStore``, ``ConfigLookup.from_store(...).save``), so
they follow whatever the current format is; only the numbers are made up (a
plausible configuration beside the bed), no optimization is run.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from fuzz_harness import Workspace

TASKS = ("feeding", "wiping_mouth", "shaving", "scratching_knee_left", "bathing_legs")
PEOPLE = ("male_50th", "female_50th")
ROOMS = ("bed", "wheelchair", "bed_no_wall", "bedroom_home")
ROBOTS = ("pr2",)

# one configuration per side of the bed, inside bed.yaml's bounds [m, rad]
BED_CONFIGS = (
    {"base_x": 0.95, "base_y": -0.85, "base_theta": math.pi / 2, "torso": 0.2,
     "bed/height": 0.1, "bed/head_rest": math.radians(40.0)},
    {"base_x": 1.4, "base_y": 0.85, "base_theta": -math.pi / 2, "torso": 0.25,
     "bed/height": 0.1, "bed/head_rest": math.radians(40.0)},
)
CHAIR_CONFIG = {"base_x": 0.9, "base_y": -0.7, "base_theta": math.pi / 2, "torso": 0.2}


def builtin_text(kind: str, name: str) -> str:
    folder = {"task": "tasks", "person": "people", "room": "rooms", "robot": "robots"}[kind]
    return (resources.files("taskcentric") / "data" / folder / f"{name}.yaml").read_text()


def make_result(task: str = "wiping_mouth", env: str = "bed",
                configs: tuple[dict[str, float], ...] = BED_CONFIGS) -> dict[str, Any]:
    """A result dict shaped as ``toc.api.optimize`` returns it (numbers made up)."""
    from taskcentric import __version__
    from taskcentric.toc.result import config_to_json

    return {
        "task": task, "env": env,
        "configs": [config_to_json(c) for c in configs],
        "score": 0.9, "reachability": 1.0, "manipulability": 0.1, "evaluations": 1000,
        "seconds": 1.0, "seed": 0, "version": __version__, "budget": "quick",
        "objective": "toc", "method": "toc", "robust_samples": 0, "error_model": None,
        "effort": None, "score_model": "optimization", "validation": None,
        "n_configs": len(configs), "reason": "made up for the fuzz suite", "arm": "left",
        "task_source": task, "env_source": env, "person": "male_50th",
        "uncontrollable": {}, "bounds": {}, "runs": [],
        "per_config": [{"reached": [True], "jlwki": [0.1], "status": "ok"} for _ in configs],
    }


@dataclass(frozen=True)
class Fixtures:
    """Paths of the valid files every suite may use."""

    root: Path
    result: Path  # a valid result.json (wiping_mouth, bed), no checksum (as by hand)
    signed_result: Path  # the same written by write_result (with its checksum)
    chair_result: Path  # a valid result.json (wiping_mouth, wheelchair)
    lookup: Path  # a valid lookup over person/offset_x, person/offset_y in the bed
    chair_lookup: Path  # ... and person/yaw in the wheelchair
    store: Path  # a store of that lookup's sweep (task wiping_mouth, env bed, quick, seed 0)
    task_file: Path
    person_file: Path
    room_file: Path
    robot_file: Path
    folder: Path  # an existing empty folder
    plain_file: Path  # an existing file that is no folder
    result_text: str
    lookup_text: str
    chair_lookup_text: str


def _grid(names: list[str], spans: list[float], n: int = 3) -> list[dict[str, float]]:
    import itertools

    axes = [[-s + 2 * s * i / (n - 1) for i in range(n)] for s in spans]
    return [dict(zip(names, row)) for row in itertools.product(*axes)]


def _lookup(ws_root: Path, name: str, env: str, names: list[str], spans: list[float],
            result: dict[str, Any]) -> tuple[Path, Path]:
    from taskcentric.toc.lookup import ConfigLookup
    from taskcentric.toc.store import ResultStore

    store = ws_root / f"{name}.sqlite"
    out = ws_root / f"{name}.json"
    with ResultStore(store, task="wiping_mouth", env=env, person="male_50th", budget="quick",
                     seed=0, method="toc") as s:
        for i, params in enumerate(_grid(names, spans)):
            r = dict(result, uncontrollable=params, score=0.8 + 0.01 * i)
            s.put(f"s{i}", params, r, 1.0)
        ConfigLookup.from_store(s).save(out)
    return out, store


def make_fixtures(ws: Workspace) -> Fixtures:
    root = ws.root / "fixtures"
    root.mkdir(exist_ok=True)
    result = make_result()
    chair = make_result(env="wheelchair", configs=(CHAIR_CONFIG,))
    result_path = root / "result.json"
    result_path.write_text(json.dumps(result, indent=2))
    from taskcentric.toc.result import write_result

    signed = root / "signed_result.json"
    write_result(signed, result)
    chair_path = root / "chair_result.json"
    chair_path.write_text(json.dumps(chair, indent=2))
    lookup, store = _lookup(root, "bed_lookup", "bed", ["person/offset_x", "person/offset_y"],
                            [0.15, 0.15], result)
    chair_lookup, _ = _lookup(root, "chair_lookup", "wheelchair",
                              ["person/offset_x", "person/offset_y", "person/yaw"],
                              [0.15, 0.15, math.radians(15)], chair)
    files = {}
    for kind, name in (("task", "wiping_mouth"), ("person", "male_50th"), ("room", "bed"),
                       ("robot", "pr2")):
        p = root / f"my_{kind}.yaml"
        p.write_text(builtin_text(kind, name))
        files[kind] = p
    folder = root / "a_folder"
    folder.mkdir(exist_ok=True)
    plain = root / "a_file.txt"
    plain.write_text("not a folder\n")
    return Fixtures(
        root=root, result=result_path, signed_result=signed, chair_result=chair_path, lookup=lookup,
        chair_lookup=chair_lookup, store=store, task_file=files["task"],
        person_file=files["person"], room_file=files["room"], robot_file=files["robot"],
        folder=folder, plain_file=plain, result_text=result_path.read_text(),
        lookup_text=lookup.read_text(), chair_lookup_text=chair_lookup.read_text(),
    )
