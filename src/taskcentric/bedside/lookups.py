"""TOC's online lookups for the bedside system, built on first use and cached.

The system asks "where should the robot stand, and how should the bed be set,
for this task with the person here?" (dissertation §3.3.3): TOC's offline
sweep over samples of the person's position, then a 1-NN lookup online
(:class:`~taskcentric.toc.lookup.ConfigLookup`). Which room model TOC runs on
depends on the condition: ``no_bed_movement`` uses the room with the bed fixed
(its bed DoFs become fixed at their lowest, flat values), as the dissertation
gave TOC "this un-actuated model of the bed".

The sweep store and the lookup live in the cache folder
(``$TASKCENTRIC_CACHE/lookups`` or ``~/.cache/taskcentric/lookups``), one per
problem digest (task, room, person and robot content, budget, method, seed,
package version): an edited task or room gets a new lookup, never a stale one.
The sweep is resumable and shows its progress; a second run waits for a first
building the same lookup and then reuses it.

The cache cannot lie: a cached lookup is used only if it records exactly the
problem asked for (a lookup copied under another task's name is not), and the
lookup and its store's rows are signed with the installation's key
(:mod:`taskcentric.cache_key`), so an entry edited with a recomputed checksum
fails its check. Whatever fails a check is rebuilt, saying so on stderr; a full
disk is an :class:`~taskcentric.errors.OutputError` naming the file, and leaves
nothing that a later run would refuse.

Online, :class:`LibrarySelector` improves on the 1-NN step. The lookup's
samples lie 15 cm apart, so the nearest sample's configurations were chosen
for a person up to 7.5 cm from the one on the bed; and they were chosen for
the mannequin's body, not this person's. The selector treats every
configuration the sweep stored as a library and picks the set (one
configuration, or two) that reaches every goal for the person as the system
believes them to be (the body model of their stature and mass, at the
estimated position) and for that position moved by ``perturb_m`` along and
across the bed (the estimate's error), on the exact model. Measured on the
paper study's first 40 randomized trials of bathing the legs (commit d5c4a15
lookups): the 1-NN sets failed 9, the library's none, in 0.43 s per selection.
"""

from __future__ import annotations

import itertools
import os
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from taskcentric.bedside.system import Selection
from taskcentric.errors import InvalidInputError, TaskcentricError

# per budget: samples of the person's offsets (1: the person centred; 9: a 3 x 3 grid over
# +-15 cm), TOC's method, and the search budget of each sample's optimization. Measured
# per sample on this machine (one core): toc 4-13 s, toc_robust 15-60 s at the quick
# search; toc_robust at the paper search ~500 s, too much for 9 lookups of 9 samples.
SAMPLES = {"quick": 1, "paper": 9}
METHOD = {"quick": "toc", "paper": "toc_robust"}
SEARCH = {"quick": "quick", "paper": "quick"}
# the quick lookups' single search restarts its pair from the two single runs when the
# first pair leaves goals unreached (TocSearch's "auto"): bathing the legs needs two
# configurations, and one pair start found them for 3 of 4 seeds, both for 4 of 4
PAIR_START = {"quick": "auto", "paper": "sides"}


def cache_dir() -> Path:
    root = os.environ.get("TASKCENTRIC_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "taskcentric"
    return base / "lookups"


def toc_room(room: str, condition: str) -> str | dict[str, Any]:
    """The room model TOC optimizes in: the room itself, or with its bed fixed."""
    if condition != "no_bed_movement":
        return room
    return fixed_bed_room(room)


def fixed_bed_room(room: str) -> str:
    """A room file beside the cache with every bed DoF fixed at its lowest, flat value."""
    import yaml

    from taskcentric.fileio import atomic_write_text, read_yaml
    from taskcentric.models.room import ROOMS_DIR, list_rooms

    path = ROOMS_DIR / f"{room}.yaml" if room in list_rooms() else Path(room)
    data = read_yaml(path, kind="room file")
    params = dict(data.get("parameters") or {})
    support = data["person"]["support"]
    for joint in ("height", "head_rest", "leg_rest"):
        params[f"{support}/{joint}"] = {"role": "fixed", "value": 0.0}
    data["parameters"] = params
    data["name"] = f"{data['name']}_fixed_bed"
    out = cache_dir() / "rooms"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        from taskcentric.fileio import output_error

        raise output_error(out, e) from None
    target = out / f"{data['name']}.yaml"
    atomic_write_text(target, yaml.safe_dump(data, sort_keys=False))
    return str(target)


def build_lookup(task: str, room: str, person: str, *, budget: str = "quick",
                 seed: int = 0, workers: int = 1,
                 progress: bool | Callable[..., None] = True):
    """The lookup for ``task`` in ``room`` for ``person`` (built now if not cached).

    A cached lookup is used only if it records this very problem and its keyed
    checksum holds; otherwise it is rebuilt (its store keeps the finished samples
    it can vouch for), saying why on stderr.
    """
    from taskcentric.cache_key import installation_key
    from taskcentric.digest import sweep_problem
    from taskcentric.fileio import output_error
    from taskcentric.models.scene import Scene
    from taskcentric.toc.lookup import ConfigLookup
    from taskcentric.toc.store import ResultStore
    from taskcentric.toc.sweep import run_sweep, sample_uncontrollable

    if budget not in SAMPLES:
        raise InvalidInputError("--budget", budget, choices=SAMPLES)
    method, search = METHOD[budget], SEARCH[budget]
    problem = sweep_problem(task, room, person=person, budget=search, method=method,
                            max_configs=2, seed=seed, pair_start=PAIR_START[budget])
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise output_error(folder, e) from None
    key = installation_key(folder)
    stem = f"{task}_{Path(room).stem}_{Path(person).stem}_{budget}_{problem.digest[:12]}"
    lookup_path = folder / f"{stem}.json"
    if lookup_path.exists() or lookup_path.is_symlink():
        try:
            return ConfigLookup.load(lookup_path, problem=problem, key=key)
        except Exception as e:  # noqa: BLE001 - a cache entry in doubt is rebuilt, not trusted
            why = str(e).removeprefix(f"{lookup_path}: ") if isinstance(
                e, TaskcentricError) else f"{type(e).__name__}: {e}"
            print(f"taskcentric: not using the cached lookup {lookup_path} ({why}); "
                  "rebuilding it", file=sys.stderr, flush=True)
            try:
                lookup_path.unlink(missing_ok=True)
            except OSError as err:
                raise output_error(lookup_path, err) from None
    scene = Scene(room, person)
    samples = sample_uncontrollable(scene, SAMPLES[budget], seed)
    with ResultStore(folder / f"{stem}.sqlite", problem, key=key, untrusted="rebuild") as store:
        report = run_sweep(task, room, person=person, samples=samples, store=store,
                           budget=search, seed=seed, max_configs=2, method=method,
                           workers=workers, progress=progress, pair_start=PAIR_START[budget])
        lookup = ConfigLookup.from_store(store, keys=report.keys)
    lookup.save(lookup_path, key=key)
    return lookup


def lookup_selector(lookup) -> Callable[[Mapping[str, float]], Selection]:
    """Wrap a fitted :class:`~taskcentric.toc.lookup.ConfigLookup` as a selector: the
    nearest sample's set (1-NN), the :class:`LibrarySelector`'s first guess. The
    system's own selection is :func:`taskcentric.bedside.run.system_selector`."""
    names = list(lookup.feature_names_)

    def select(offsets: Mapping[str, float]) -> Selection:
        row = np.array([[float(offsets.get(n, 0.0)) for n in names]])
        i = int(lookup.predict_index(row)[0])
        result = lookup.results_[i]
        query = {n: float(v) for n, v in zip(names, row[0])}
        return Selection(list(result.get("configs", [])), query,
                         float(np.linalg.norm(lookup.X_[i] - row[0])), result.get("score"))

    return select


PERTURB_M = 0.025  # about twice the body fit's mean error (1.1 cm across, 0.8 cm along)


class LibrarySelector:
    """Choose, online, the stored configuration set that holds for the person as sensed.

    Args:
        lookup: a fitted :class:`~taskcentric.toc.lookup.ConfigLookup`; every
            configuration of every sample is a candidate.
        task: the task (name or file).
        room: the room TOC ran on (name or file; see :func:`toc_room`).
        person_model: the person as the system knows them (a profile).
        perturb_m: how far the estimated position is moved along and across the bed
            for the robustness check [m].

    A candidate set is one configuration or two. Its value, compared in order:
    the share of the five positions (the estimate and the estimate moved by
    ``+-perturb_m`` along and across) at which together they reach every goal;
    the share of goals reached over those positions; fewer configurations; the
    nearest sample's own set; TC-manipulability at the estimate. Scoring uses the
    exact model, the room's free parameters (a head that may turn) maximized as
    TOC does.
    """

    def __init__(self, lookup, task: str, room: str, person_model, *,
                 perturb_m: float = PERTURB_M) -> None:
        from taskcentric.models.scene import Scene
        from taskcentric.tasks import load_task
        from taskcentric.toc.result import config_from_json

        self.nearest = lookup_selector(lookup)
        self.task = load_task(task)
        self.scene = Scene(room, person_model, variant="exact")
        self.perturb_m = float(perturb_m)
        self.library: list[dict[str, float]] = []
        self._json: list[dict[str, Any]] = []
        for result in lookup.results_:
            for c in result.get("configs", []):
                values = config_from_json(c)
                if values not in self.library:
                    self.library.append(values)
                    self._json.append(c)

    def _index(self, c: Mapping[str, Any]) -> int:
        return self._json.index(c) if c in self._json else -1

    def __call__(self, offsets: Mapping[str, float]) -> Selection:
        from taskcentric.toc.scoring import TocScorer

        near = self.nearest(offsets)
        if not self.library:
            return near
        est = {k: float(v) for k, v in offsets.items() if k in self.scene.parameters
               and self.scene.parameters[k].role == "uncontrollable"}
        poses = [est] + [{**est, k: est[k] + s * self.perturb_m}
                         for k in sorted(est) for s in (-1.0, 1.0)]
        reached, manip = [], None
        for i, pose in enumerate(poses):
            per = TocScorer(self.scene, self.task, uncontrollable=pose).score_configs(
                self.library)
            reached.append(np.array([c.reached for c in per]))
            if i == 0:
                manip = np.array([c.manip for c in per])
        R = np.stack(reached)  # (poses, library, goals)
        w = np.asarray(self.task.weights)
        own = tuple(sorted(self._index(c) for c in near.configs))
        n = len(self.library)
        candidates = [(i,) for i in range(n)] + list(itertools.combinations(range(n), 2))

        def value(s: tuple[int, ...]) -> tuple[float, float, int, bool, float]:
            union = np.logical_or.reduce([R[:, i] for i in s])
            m = np.max([manip[i] * R[0, i] for i in s], axis=0)
            return (float(union.all(axis=1).mean()), float(union.mean()), -len(s),
                    tuple(sorted(s)) == own, float(w @ m))

        best = max(candidates, key=value)
        v = value(best)
        how = (f"the library's best of {len(candidates)} sets from {n} stored configurations:"
               f" every goal at {v[0] * len(poses):.0f} of {len(poses)} positions within "
               f"{self.perturb_m * 100:.1f} cm of the estimate"
               + (" (the nearest sample's own set)" if v[3] else ""))
        return Selection([self._json[i] for i in best], near.query, near.distance, v[0], how)
