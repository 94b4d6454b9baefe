"""TC-reachability, TC-manipulability and the TOC objective of a configuration set.

A *configuration* holds the robot's base pose and torso plus the controllable
furniture (bed height, head-rest angle). For a set of ``n`` configurations, a
task and the uncontrollable parameters ``h`` (where the person is)::

    P_R = sum_k w_k max_{r in set, b in free} W(r, x_k)            (Eq. 2.3-2.4)
    P_M = sum_k w_k max_{r in set, b in free} F(r, x_k)            (Eq. 2.8-2.9)
    S   = alpha P_R + beta(n) P_M,  alpha = 1, beta(n) = 0.1 0.95^(n-1)   (Eq. 2.10-2.11)

``W`` is 1 when a collision-free IK solution reaches goal ``x_k`` and ``F`` the
best JLWKI among them (0 if none). The score of a set is the best over its
non-empty subsets, so a pair that does no better than one of its members
reports that member (the original's "min of three" rule): the result says
whether one or two configurations are used, with the score of each.

Where nothing is reached (``P_R = 0``) the score is a negative heuristic that
pulls the search toward the goals, ordered as in the original: a base far from
every goal is worst and grows worse with distance; a base in collision is next;
a base near the goals that reaches none scores by how far the goals are from
the arm's shoulder.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import InvalidInputError
from taskcentric.models.scene import ROBOT_PARAMETERS, Scene
from taskcentric.reach import ReachEvaluator
from taskcentric.spatial import invert_transform
from taskcentric.tasks.spec import TaskSpec

FloatArray = NDArray[np.float64]

ALPHA = 1.0
OBJECTIVES = ("toc", "reach", "capability_map", "capability_map_collision")
FAR_M = 1.25  # a base farther than this (horizontally) from every goal reaches none


def beta(n: int) -> float:
    """Eq. 2.11: the manipulability weight of a set of ``n`` configurations."""
    return 0.1 * 0.95 ** (n - 1)


@dataclass(frozen=True)
class ConfigScore:
    """One configuration: per goal ``reached`` and ``manip`` (max over free parameters),
    and ``heuristic`` (< 0; meaningful when nothing is reached)."""

    reached: NDArray[np.bool_]
    manip: FloatArray
    heuristic: float
    status: str  # ok | far | base_collision | unreached
    value: FloatArray | None = None  # per-goal reach value of a baseline objective

    def goal_values(self) -> FloatArray:
        """What each goal contributes to the reach term: 1/0, or a baseline's value."""
        return self.reached.astype(float) if self.value is None else self.value


@dataclass(frozen=True)
class SetScore:
    """The score of a configuration set and how it was reached."""

    score: float
    reachability: float
    manipulability: float
    used: tuple[int, ...]  # indices of the configurations the best subset uses
    subset_scores: dict[tuple[int, ...], float] = field(default_factory=dict)
    per_config: tuple[ConfigScore, ...] = ()


class TocScorer:
    """Scores configurations of one task in one scene.

    Args:
        scene: the scene (optimization or exact variant).
        task: the task.
        uncontrollable: values of the uncontrollable parameters ``h`` (default: nominal).
        arm: which arm (default: the task's).
        step: redundant-joint sweep step [rad].
        objective: ``toc`` (Eq. 2.10), or a baseline's (dissertation 2.4.2):
            ``reach`` (the IK-solver baseline: TC-reachability only),
            ``capability_map`` (mean capability of the goal positions, no IK and no
            collisions), ``capability_map_collision`` (a goal's capability counts
            only with a collision-free IK solution).
        capability_map: the :class:`~taskcentric.evaluation.capability_map.CapabilityMap`
            the capability objectives look goals up in.
    """

    def __init__(
        self,
        scene: Scene,
        task: TaskSpec,
        *,
        uncontrollable: Mapping[str, float] | None = None,
        arm: str | None = None,
        step: float = 0.1,
        objective: str = "toc",
        capability_map=None,
    ) -> None:
        if objective not in OBJECTIVES:
            raise InvalidInputError("objective", objective, choices=OBJECTIVES)
        if objective.startswith("capability_map") and capability_map is None:
            raise InvalidInputError("capability_map", None, f"a capability map for {objective}")
        self.objective = objective
        self.capability_map = capability_map
        self.beta = beta if objective == "toc" else (lambda n: 0.0)
        self.scene = scene
        self.task = task
        self.arm = arm or task.arm
        self.evaluator = ReachEvaluator(scene, self.arm, step=step)
        self.weights = np.asarray(task.weights)
        unc = dict(uncontrollable or {})
        for k in unc:
            if k not in scene.parameters or scene.parameters[k].role != "uncontrollable":
                raise InvalidInputError(
                    "uncontrollable parameter", k, choices=scene.parameter_names("uncontrollable")
                )
        self.uncontrollable = unc
        # every configuration is scored from the nominal person unless it says otherwise
        # (the scene keeps the values of parameters a call leaves out)
        self._nominal = {n: p.default for n, p in scene.parameters.items()
                         if p.role == "uncontrollable"}
        free = [p for p in scene.parameters.values() if p.role == "free"]
        grids = [p.values or (p.default,) for p in free]
        self.free_names = [p.name for p in free]
        self.free_grid = list(itertools.product(*grids)) or [()]
        self.n_evaluations = 0

    # -- configurations ---------------------------------------------------
    def score_config(self, config: Mapping[str, float]) -> ConfigScore:
        """Reach and JLWKI per goal from one configuration (all scene parameters)."""
        return self.score_configs([config])[0]

    def score_configs(self, configs: Sequence[Mapping[str, float]]) -> list[ConfigScore]:
        """Score many configurations with one batched reach evaluation (a population)."""
        n = self.task.n_goals
        per: list[dict] = []
        cases, owners = [], []
        for k, config in enumerate(configs):
            self.n_evaluations += 1
            st = {"best_h": -np.inf, "status": "unreached", "ok": False}
            for b in self.free_grid:
                # a configuration's own uncontrollable values (robust scoring) win
                values = {**self._nominal, **self.uncontrollable, **config,
                          **dict(zip(self.free_names, b))}
                goals, d, placed = self.place(values)
                if placed == "far":
                    h, status = -1.0 - 2.0 * (d - FAR_M), "far"
                elif placed == "base_collision":
                    h, status = -0.75 - 0.2 * (FAR_M - d) / FAR_M, "base_collision"
                else:
                    st["ok"] = True
                    shoulder = self.scene.shoulder_world()
                    excess = np.maximum(
                        np.linalg.norm(goals[:, :3, 3] - shoulder, axis=1) - 0.5, 0.0)
                    h, status = -0.5 * float(np.mean(np.minimum(excess, 1.0))) - 0.01, "unreached"
                    if self.objective != "capability_map":
                        cases.append(self.evaluator.case(goals))
                        owners.append(k)
                    if self.capability_map is not None:
                        base_goals = invert_transform(self.scene.world_T_base()) @ goals
                        cap = self.capability_map.score(base_goals[:, :3, 3],
                                                        float(values["torso"]))
                        st["cap"] = np.maximum(st.get("cap", 0.0), cap)
                if h > st["best_h"]:
                    st["best_h"], st["status"] = h, status
            per.append(st)
        reached = np.zeros((len(configs), n), dtype=bool)
        manip = np.zeros((len(configs), n))
        for k, res in zip(owners, self.evaluator.evaluate_many(cases)):
            reached[k] |= res.reached
            manip[k] = np.maximum(manip[k], res.jlwki)
        out = []
        for k, st in enumerate(per):
            value = None
            if self.objective == "capability_map":
                value = np.broadcast_to(st.get("cap", 0.0), (n,)).astype(float)
            elif self.objective == "capability_map_collision":
                value = np.where(reached[k], np.broadcast_to(st.get("cap", 0.0), (n,)), 0.0)
            good = reached[k].any() if value is None else bool(np.any(value > 0))
            status = "ok" if good else ("unreached" if st["ok"] else st["status"])
            out.append(ConfigScore(reached[k], manip[k], float(st["best_h"]), status, value))
        return out

    def place(self, values: Mapping[str, float]) -> tuple[FloatArray, float, str]:
        """Configure the scene at ``values`` (every scene parameter): the goals in the
        world ``(n, 4, 4)``, the horizontal distance from the base to the nearest goal
        [m], and ``far`` (beyond ``FAR_M``), ``base_collision`` or ``ok``."""
        self.scene.configure(values, arm=self.arm)
        goals = self.scene.goals_world(self.task)
        xy = np.array([values["base_x"], values["base_y"]])
        d = float(np.linalg.norm(goals[:, :2, 3] - xy, axis=1).min())
        if d > FAR_M:
            return goals, d, "far"
        return goals, d, "base_collision" if self.scene.robot_in_collision() else "ok"

    # -- sets ---------------------------------------------------------------
    def score_set(self, configs: Sequence[Mapping[str, float]]) -> SetScore:
        """The score of a set of configurations (best over its non-empty subsets)."""
        return self.score_sets([configs])[0]

    def check_sets(self, sets: Sequence[Sequence[Mapping[str, float]]]) -> None:
        """Every set to score has at least one configuration."""
        for c in sets:
            if not c:
                raise InvalidInputError("configs", c, "at least one configuration")

    def score_sets(self, sets: Sequence[Sequence[Mapping[str, float]]]) -> list[SetScore]:
        """Scores of many sets, every configuration of all of them in one batch."""
        self.check_sets(sets)
        flat = [c for cs in sets for c in cs]
        scores = self.score_configs(flat)
        out, i = [], 0
        for cs in sets:
            out.append(combine(scores[i:i + len(cs)], self.weights, self.beta))
            i += len(cs)
        return out


def combine(per: Sequence[ConfigScore], weights: FloatArray, beta_n=beta) -> SetScore:
    """Best subset score of per-configuration results (Eq. 2.10-2.11); ``beta_n`` is
    the manipulability weight of a set size (0 for the reach-only baselines)."""
    n = len(per)
    best: tuple[float, float, float, tuple[int, ...]] | None = None
    subset_scores: dict[tuple[int, ...], float] = {}
    for size in range(1, n + 1):
        for sub in itertools.combinations(range(n), size):
            pr, pm = subset_terms(per, sub, weights)
            if pr > 0:
                s = ALPHA * pr + beta_n(size) * pm
            else:
                s = max(per[i].heuristic for i in sub)
            subset_scores[sub] = s
            if best is None or s > best[0] + 1e-12:
                best = (s, pr, pm, sub)
    assert best is not None
    return SetScore(best[0], best[1], best[2], best[3], subset_scores, tuple(per))


def subset_terms(per: Sequence[ConfigScore], sub: Sequence[int],
                 weights: FloatArray) -> tuple[float, float]:
    """(P_R, P_M) of the configurations ``sub`` of ``per`` together: each goal counts
    by the best of them (Eq. 2.3-2.4, 2.8-2.9)."""
    reached = np.logical_or.reduce([per[i].reached for i in sub])
    manip = np.max([per[i].manip for i in sub], axis=0)
    value = np.max([per[i].goal_values() for i in sub], axis=0)
    return float(weights @ value), float(weights @ (manip * reached))


def controllable_names(scene: Scene) -> list[str]:
    """The parameters of one configuration: robot first, then controllable furniture."""
    furn = [
        n
        for n, p in scene.parameters.items()
        if p.role == "controllable" and n not in ROBOT_PARAMETERS
    ]
    return list(ROBOT_PARAMETERS) + furn

