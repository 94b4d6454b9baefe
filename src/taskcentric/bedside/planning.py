"""Task planning for the bedside system: the original's PDDL domain, solved by Fast Downward.

The system plans each task with the ``adl`` domain of the original (dissertation
§3.3.4, Fig. 3.6; ``data/pddl/adl.pddl``): 11 actions from "find the bed's tag" to
"do the task", with negative preconditions. A problem is generated from the current
state, Fast Downward (through Unified Planning) solves it, and the plan comes back as
ground actions whose preconditions and effects are spelled out as atoms, so that an
executor can check each step against the sensed state before it starts and after it
ends, and replan when they disagree::

    from taskcentric.bedside import planning

    state = planning.INITIAL_STATE                   # the original's: too close to the bed
    p = planning.plan(state, "feeding", "autobed")   # Plan of 11 GroundActions
    planning.validate(p, state, "feeding", "autobed")
    for step in p.actions:
        assert planning.holds(step.pre, state)
        state = planning.apply(step, state)          # or: the state sensed after the step
        assert planning.holds(step.post, state)

A state is the set of atoms that are true (closed world): an atom is a predicate
name and its arguments, ``("found-tag", "autobed")``,
``("configured", "bed", "feeding", "autobed")``; names are PDDL names, lower case.

Unified Planning is imported on first use; without it every call raises
:class:`PlannerMissingError` with the ``pip install`` line.
"""

from __future__ import annotations

import contextlib
import itertools
import time
import warnings
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from typing import TYPE_CHECKING, Any

from taskcentric.errors import (
    InvalidInputError,
    MissingDependencyError,
    ModelFileError,
    PlanningError,
    UnknownNameError,
)

if TYPE_CHECKING:  # Unified Planning is imported lazily
    from unified_planning.model import Problem

__all__ = [
    "DEFAULT_ENGINE",
    "DEFAULT_TIMEOUT_S",
    "INITIAL_STATE",
    "MENU_TASKS",
    "Atom",
    "Conditions",
    "Domain",
    "GroundAction",
    "InvalidPlanError",
    "NoPlanError",
    "Plan",
    "PlannerMissingError",
    "PlannerTimeoutError",
    "State",
    "apply",
    "default_domain",
    "holds",
    "make_problem",
    "plan",
    "problem_pddl",
    "unmet",
    "validate",
]

Atom = tuple[str, ...]
"""A ground atom: predicate name, then its arguments, e.g. ``("too-close", "autobed")``."""

DEFAULT_ENGINE = "fast-downward"
"""Unified Planning's name of the Fast Downward engine (satisficing: lazy greedy, FF and
landmarks). Its optimal configuration (A* with LM-cut) refuses this domain: the
``forall`` precondition of ``move_robot`` becomes an axiom, which LM-cut does not support."""

DEFAULT_TIMEOUT_S = 10.0
"""Planner time limit [s]; the domain solves in 0.15-0.3 s (benchmarks/bench_planning.py)."""

MENU_TASKS: Mapping[str, str] = {
    "FEEDING": "feeding",
    "SHAVING": "shaving",
    "BATHING": "bathing_legs",
    "DRESSING": "arm_hygiene",
    "WIPING_MOUTH": "wiping_mouth",
    "FOREHEAD": "wiping_forehead",
    "BLANKET": "adjusting_blanket",
    "SCRATCHING": "scratching_knee_left",
}
"""The original task menu's values (``vci-www``: Feed, Shaving, Bathe Lower Legs, Arm
Hygiene, Wipe Mouth, Wipe Forehead, Adjust Blanket by Knees, Wipe Left Knee) mapped to
taskcentric's built-in task names, which are also task constants of the domain. The
original mapped them to its own score files (original_system.md §8): BLANKET to
blanket_feet_knees, FEEDING to feeding_trajectory, BATHING to bathe_legs, DRESSING to
arm_cuffs."""

# --------------------------------------------------------------------- errors


class PlannerMissingError(PlanningError, MissingDependencyError):
    """Unified Planning or its Fast Downward engine is not installed."""

    def __init__(self, module: str) -> None:
        MissingDependencyError.__init__(self, module, "planning")


class NoPlanError(PlanningError):
    """The goal cannot be reached from this state (the planner proved it, or gave up).

    Attributes:
        task, model: the goal ``task-completed(task, model)``.
        state: the state planned from.
        proven: True when the planner proved that no plan exists.
    """

    def __init__(self, task: str, model: str, state: State, *, proven: bool) -> None:
        self.task, self.model, self.state, self.proven = task, model, state, proven
        how = "proved unreachable" if proven else "not reached (search incomplete)"
        super().__init__(
            f"no plan completes {task} on {model}: the goal is {how} from the state "
            f"{state}; check the sensed state (or reset the system) and plan again"
        )


class PlannerTimeoutError(PlanningError, TimeoutError):
    """The planner found no plan within its time limit."""

    def __init__(self, task: str, model: str, timeout_s: float) -> None:
        self.task, self.model, self.timeout_s = task, model, timeout_s
        super().__init__(
            f"the planner found no plan for {task} on {model} within {timeout_s:g} s; "
            f"plan again with a larger timeout_s (the domain usually solves in 0.2 s)"
        )


class InvalidPlanError(PlanningError):
    """A plan does not reach the goal from the state it is to run from.

    Attributes:
        step: index of the first step that cannot run, or None when every step runs
            and the goal is still not reached.
        reason: what Unified Planning's validator reported.
    """

    def __init__(self, task: str, model: str, step: int | None, reason: str) -> None:
        self.task, self.model, self.step, self.reason = task, model, step, reason
        super().__init__(
            f"the plan for {task} on {model} is not valid from this state: {reason}; "
            f"replan from the sensed state"
        )


# ------------------------------------------------------------------ plain data


def _atom(a: Iterable[str]) -> Atom:
    atom = () if isinstance(a, str) else tuple(str(x).lower() for x in a)
    if not atom:
        raise InvalidInputError("atom", atom, "a predicate name and its arguments")
    return atom


@dataclass(frozen=True)
class State:
    """The atoms that are true; every other atom is false (closed world).

    ``State([("too-close", "autobed")])``; names are lower-cased. Which predicates
    and objects exist is the domain's business (:meth:`Domain.check_state`).
    """

    atoms: frozenset[Atom] = frozenset()

    def __init__(self, atoms: Iterable[Iterable[str]] = ()) -> None:
        object.__setattr__(self, "atoms", frozenset(_atom(a) for a in atoms))

    def __contains__(self, atom: object) -> bool:
        return atom in self.atoms

    def __iter__(self) -> Iterator[Atom]:
        return iter(sorted(self.atoms))

    def __len__(self) -> int:
        return len(self.atoms)

    def __str__(self) -> str:
        return "{" + ", ".join(_fmt(a) for a in self) + "}"

    def with_(self, *atoms: Iterable[str]) -> State:
        """This state with ``atoms`` true."""
        return State(self.atoms | {_atom(a) for a in atoms})

    def without(self, *atoms: Iterable[str]) -> State:
        """This state with ``atoms`` false."""
        return State(self.atoms - {_atom(a) for a in atoms})


INITIAL_STATE = State([("too-close", "autobed")])
"""The original problem file's init: the robot starts too close to the Autobed."""


def _fmt(atom: Atom) -> str:
    return "(" + " ".join(atom) + ")"


@dataclass(frozen=True)
class Conditions:
    """Atoms that must be true (``positive``) and atoms that must be false (``negative``)."""

    positive: frozenset[Atom] = frozenset()
    negative: frozenset[Atom] = frozenset()

    def __bool__(self) -> bool:
        return bool(self.positive or self.negative)

    def __str__(self) -> str:
        parts = [_fmt(a) for a in sorted(self.positive)]
        parts += ["(not " + _fmt(a) + ")" for a in sorted(self.negative)]
        return " ".join(parts) if parts else "(none)"


@dataclass(frozen=True)
class GroundAction:
    """One step of a plan: an action of the domain with its arguments bound.

    Attributes:
        name: the action's name, e.g. ``"call_base_selection"``.
        args: its arguments, e.g. ``("feeding", "autobed")``.
        pre: the precondition, quantifiers expanded over the domain's objects.
        add: atoms the action makes true (``forall`` effects expanded).
        delete: atoms the action makes false.
    """

    name: str
    args: tuple[str, ...]
    pre: Conditions
    add: frozenset[Atom]
    delete: frozenset[Atom]

    @property
    def post(self) -> Conditions:
        """What must hold when the action has ended: its add effects true, its delete
        effects false (PDDL applies deletes first, so an atom both deleted and added is
        true)."""
        return Conditions(self.add, self.delete - self.add)

    def __str__(self) -> str:
        return "(" + " ".join((self.name, *self.args)) + ")"


@dataclass(frozen=True)
class Plan:
    """A sequential plan for ``task-completed(task, model)``.

    Attributes:
        task, model: the goal.
        actions: the steps in order; empty when the goal already holds.
        engine: the planner that found it.
        time_s: wall time of the planner call [s] (problem writing, translation, search).
    """

    task: str
    model: str
    actions: tuple[GroundAction, ...]
    engine: str = DEFAULT_ENGINE
    time_s: float = field(default=0.0, compare=False)

    def __len__(self) -> int:
        return len(self.actions)

    def __iter__(self) -> Iterator[GroundAction]:
        return iter(self.actions)

    @property
    def names(self) -> tuple[str, ...]:
        """The action names in order."""
        return tuple(a.name for a in self.actions)

    def __str__(self) -> str:
        return "\n".join(str(a) for a in self.actions)


def holds(conditions: Conditions, state: State) -> bool:
    """Whether every positive atom of ``conditions`` is in ``state`` and no negative one is."""
    return conditions.positive <= state.atoms and conditions.negative.isdisjoint(state.atoms)


def unmet(conditions: Conditions, state: State) -> Conditions:
    """The atoms of ``conditions`` that ``state`` violates (empty when they hold)."""
    return Conditions(conditions.positive - state.atoms, conditions.negative & state.atoms)


def apply(action: GroundAction, state: State) -> State:
    """The state after ``action`` (PDDL semantics: deletes, then adds). Does not check
    the precondition; see :func:`holds`."""
    return State((state.atoms - action.delete) | action.add)


# --------------------------------------------------------------------- domain


def _up() -> Any:
    """Unified Planning's environment, silenced (no credits banner on each engine).

    The global environment: Unified Planning builds some expressions (the variables of
    a ``forall``) in it whatever environment the reader is given."""
    try:
        from unified_planning.shortcuts import get_environment
    except ImportError:
        raise PlannerMissingError("unified-planning") from None
    env = get_environment()
    env.credits_stream = None
    return env


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Unified Planning's reader calls pyparsing's deprecated names (pyparsing >= 3.3
    warns on each): not ours to fix, and not the user's."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", module=r"unified_planning(\.|$)")
        yield


@cache
def _private_fast_downward() -> type:
    """up-fast-downward's planner with the translator's output in the planner's own
    temporary folder. Its driver writes ``output.sas`` in the working folder by default,
    so plans computed at once in one folder (test workers, a sweep's processes) read
    each other's translation and answer for the wrong task, or none."""
    import os

    from up_fast_downward import FastDownwardPDDLPlanner

    class PrivateFastDownward(FastDownwardPDDLPlanner):
        def _base_cmd(self, plan_filename: str) -> list[str]:
            cmd = super()._base_cmd(plan_filename)
            sas = os.path.join(os.path.dirname(plan_filename), "output.sas")
            return [*cmd[:2], "--sas-file", sas, *cmd[2:]]  # a driver option, first

    return PrivateFastDownward


class Domain:
    """A PDDL domain read once by Unified Planning, grounded on demand.

    Attributes:
        path: the domain file.
        env: the Unified Planning environment it was read in (the global one).
        up_problem: the domain as Unified Planning read it (a ``Problem`` without init
            or goal; :meth:`make_problem` copies it).
        name: the domain's name (``adl``).
        tasks: the task constants (type ``task``), sorted.
        models: the model constants (type ``model``): ``autobed``, ``wheelchair``.
        predicates: predicate name -> the types of its parameters.
        action_params: action name -> the types of its parameters.
    """

    def __init__(self, path: str) -> None:
        self.path = str(path)
        self.env = _up()
        from unified_planning.io import PDDLReader

        try:
            with _quiet():
                self.up_problem: Problem = PDDLReader(self.env).parse_problem(self.path)
        except OSError as e:
            raise ModelFileError(self.path, f"cannot read the domain: {e}") from None
        except Exception as e:  # pyparsing and UP raise many kinds for a bad file
            raise ModelFileError(self.path, f"not a valid PDDL domain: {e}") from None
        p = self.up_problem
        self.name: str = p.name
        self._objects = {o.name: o for o in p.all_objects}
        self._fluents = {f.name: f for f in p.fluents}
        self._actions = {a.name: a for a in p.actions}
        self.predicates: dict[str, tuple[str, ...]] = {
            f.name: tuple(s.type.name for s in f.signature) for f in p.fluents
        }
        self.action_params: dict[str, tuple[str, ...]] = {
            a.name: tuple(q.type.name for q in a.parameters) for a in p.actions
        }
        self._of_type = {t.name: tuple(sorted(o.name for o in p.objects(t))) for t in p.user_types}
        self.tasks = self.objects_of("task")
        self.models = self.objects_of("model")
        if self.predicates.get("task-completed") != ("task", "model"):
            raise ModelFileError(self.path, "needs (task-completed ?t - task ?m - model), the goal")
        self._ground_cache: dict[tuple[str, tuple[str, ...]], GroundAction] = {}

    def __repr__(self) -> str:
        return f"Domain({self.path!r})"

    def objects_of(self, type_name: str) -> tuple[str, ...]:
        """Names of the objects of a type or of its subtypes, sorted."""
        if type_name not in self._of_type:
            raise UnknownNameError("type", type_name, self._of_type, source=self.path)
        return self._of_type[type_name]

    # ---------------------------------------------------------------- checks

    def check_name(self, kind: str, value: str) -> str:
        """``value`` lower-cased if it is a ``task`` or ``model`` of the domain; else
        :class:`UnknownNameError` listing the valid names."""
        choices = self.tasks if kind == "task" else self.models
        v = str(value).lower()
        if v not in choices:
            raise UnknownNameError(kind, str(value), choices)
        return v

    def check_atom(self, atom: Atom) -> None:
        """Raise unless ``atom`` names a predicate with arguments of the right types."""
        pred, *args = atom
        if pred not in self.predicates:
            raise UnknownNameError("predicate", pred, self.predicates)
        types = self.predicates[pred]
        if len(args) != len(types):
            n = f"{len(types)} argument{'s' if len(types) != 1 else ''}"
            raise InvalidInputError(f"arguments of {pred}", tuple(args), f"{n} ({' '.join(types)})")
        for a, t in zip(args, types):
            if a not in self._objects:
                raise UnknownNameError(f"object of {_fmt(atom)}", a, self._objects)
            if a not in self.objects_of(t):
                raise InvalidInputError(
                    f"argument {a} of {_fmt(atom)}", a, choices=self.objects_of(t)
                )

    def check_state(self, state: State) -> None:
        """Raise unless every atom of ``state`` is an atom of this domain."""
        for atom in state:
            self.check_atom(atom)

    # -------------------------------------------------------------- grounding

    def ground(self, name: str, args: Iterable[str] = ()) -> GroundAction:
        """The action ``name`` with ``args`` bound: precondition and effects as atoms."""
        args = tuple(str(a).lower() for a in args)
        key = (name, args)
        if key in self._ground_cache:
            return self._ground_cache[key]
        if name not in self._actions:
            raise UnknownNameError("action", name, self._actions)
        action = self._actions[name]
        if len(args) != len(action.parameters):
            raise InvalidInputError(
                f"arguments of {name}", args, f"{len(action.parameters)} arguments"
            )
        for a, q in zip(args, action.parameters):
            if a not in self.objects_of(q.type.name):
                raise InvalidInputError(
                    f"argument {q.name} of {name}", a, choices=self.objects_of(q.type.name)
                )
        binding = {q.name: a for q, a in zip(action.parameters, args)}
        pos: set[Atom] = set()
        neg: set[Atom] = set()
        for c in action.preconditions:
            for value, atom in self._literals(c, binding, name):
                (pos if value else neg).add(atom)
        add: set[Atom] = set()
        delete: set[Atom] = set()
        for e in action.effects:
            if not e.condition.is_true() or not e.is_assignment() or not e.value.is_bool_constant():
                raise ModelFileError(self.path, f"{name}: unsupported effect {e}")
            for b in self._bindings(e.forall, binding):
                (add if e.value.is_true() else delete).add(self._fluent_atom(e.fluent, b))
        g = GroundAction(
            name,
            args,
            Conditions(frozenset(pos), frozenset(neg)),
            frozenset(add),
            frozenset(delete),
        )
        self._ground_cache[key] = g
        return g

    def ground_actions(self) -> tuple[GroundAction, ...]:
        """Every ground action of the domain (each action over all typed arguments)."""
        out = []
        for name, types in self.action_params.items():
            for args in itertools.product(*(self.objects_of(t) for t in types)):
                out.append(self.ground(name, args))
        return tuple(out)

    def atoms(self) -> tuple[Atom, ...]:
        """Every ground atom of the domain (each predicate over all typed arguments)."""
        return tuple(
            (pred, *args)
            for pred, types in self.predicates.items()
            for args in itertools.product(*(self.objects_of(t) for t in types))
        )

    def _bindings(self, variables: Iterable[Any], binding: dict[str, str]) -> Iterator[dict]:
        variables = tuple(variables)
        domains = [self.objects_of(v.type.name) for v in variables]
        for combo in itertools.product(*domains):
            yield binding | {v.name: o for v, o in zip(variables, combo)}

    def _literals(
        self, node: Any, binding: dict[str, str], where: str
    ) -> Iterator[tuple[bool, Atom]]:
        if node.is_and():
            for a in node.args:
                yield from self._literals(a, binding, where)
        elif node.is_not() and node.arg(0).is_fluent_exp():
            yield False, self._fluent_atom(node.arg(0), binding)
        elif node.is_fluent_exp():
            yield True, self._fluent_atom(node, binding)
        elif node.is_forall():
            for b in self._bindings(node.variables(), binding):
                yield from self._literals(node.arg(0), b, where)
        elif node.is_true():
            return
        else:  # disjunctions, existentials, equality: not in the adl domain
            raise ModelFileError(self.path, f"{where}: unsupported precondition {node}")

    def _fluent_atom(self, node: Any, binding: dict[str, str]) -> Atom:
        args = []
        for a in node.args:
            if a.is_parameter_exp():
                args.append(binding[a.parameter().name])
            elif a.is_variable_exp():
                args.append(binding[a.variable().name])
            elif a.is_object_exp():
                args.append(a.object().name)
            else:
                raise ModelFileError(self.path, f"unsupported argument {a} in {node}")
        return (node.fluent().name, *args)

    # ---------------------------------------------------------------- problems

    def make_problem(self, state: State, task: str, model: str) -> Problem:
        """The Unified Planning problem: init ``state``, goal ``task-completed(task, model)``."""
        task, model = self.check_name("task", task), self.check_name("model", model)
        self.check_state(state)
        p = self.up_problem.clone()
        p.name = f"{self.name}-{task}-{model}"
        for pred, *args in state:
            p.set_initial_value(self._fluents[pred](*(self._objects[a] for a in args)), True)
        p.add_goal(self._fluents["task-completed"](self._objects[task], self._objects[model]))
        return p

    def up_atom(self, atom: Atom) -> Any:
        """``atom`` as a Unified Planning fluent expression."""
        self.check_atom(atom)
        pred, *args = atom
        return self._fluents[pred](*(self._objects[a] for a in args))

    def up_action(self, action: GroundAction) -> Any:
        """``action`` as a Unified Planning ``ActionInstance``."""
        from unified_planning.plans import ActionInstance

        if action.name not in self._actions:
            raise UnknownNameError("action", action.name, self._actions)
        return ActionInstance(
            self._actions[action.name], tuple(self._objects[x] for x in action.args)
        )

    def to_up_plan(self, plan: Plan) -> Any:
        """``plan`` as a Unified Planning ``SequentialPlan``."""
        from unified_planning.plans import SequentialPlan

        return SequentialPlan([self.up_action(a) for a in plan.actions], environment=self.env)

    def from_up_plan(self, up_plan: Any, task: str, model: str, **kw: Any) -> Plan:
        """A Unified Planning ``SequentialPlan`` as a :class:`Plan` of ground actions."""
        steps = tuple(
            self.ground(ai.action.name, (p.object().name for p in ai.actual_parameters))
            for ai in up_plan.actions
        )
        return Plan(task, model, steps, **kw)


@cache
def _default_domain() -> Domain:
    path = resources.files("taskcentric") / "data" / "pddl" / "adl.pddl"
    return Domain(str(path))


def default_domain() -> Domain:
    """The built-in ``adl`` domain (``taskcentric/data/pddl/adl.pddl``), read once."""
    return _default_domain()


def make_problem(state: State, task: str, model: str, *, domain: Domain | None = None) -> Problem:
    """The planning problem from ``state`` to ``task-completed(task, model)`` (a Unified
    Planning ``Problem``; see :meth:`Domain.make_problem`)."""
    return (domain or default_domain()).make_problem(state, task, model)


def problem_pddl(state: State, task: str, model: str, *, domain: Domain | None = None) -> str:
    """The problem as a PDDL problem file for the domain (for a run record), in the form
    of the original's ``adl.problem``: every object is a domain constant, so the file
    holds only ``:init`` and ``:goal``."""
    d = domain or default_domain()
    task, model = d.check_name("task", task), d.check_name("model", model)
    d.check_state(state)
    init = "\n  ".join(_fmt(a) for a in state)
    return (
        f"(define (problem {d.name}-{task}-{model})\n"
        f" (:domain {d.name})\n"
        f" (:init\n  {init})\n"
        f" (:goal (task-completed {task} {model})))\n"
    )


def plan(
    state: State,
    task: str,
    model: str,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    *,
    engine: str = DEFAULT_ENGINE,
    domain: Domain | None = None,
) -> Plan:
    """A plan from ``state`` to ``task-completed(task, model)``, found by ``engine``.

    Args:
        state: the current (sensed) state.
        task: a task constant of the domain, e.g. ``"feeding"`` (see :data:`MENU_TASKS`).
        model: ``"autobed"`` or ``"wheelchair"``.
        timeout_s: planner time limit [s].
        engine: a Unified Planning engine name.
        domain: the domain; the built-in ``adl`` domain by default.

    Raises:
        NoPlanError: the goal cannot be reached from ``state``.
        PlannerTimeoutError: no plan within ``timeout_s``.
        PlannerMissingError: Unified Planning or the engine is not installed.
        PlanningError: the engine failed otherwise (its last error line is quoted).
    """
    if not timeout_s > 0:
        raise InvalidInputError("timeout_s", timeout_s, "a positive number of seconds")
    d = domain or default_domain()
    task, model = d.check_name("task", task), d.check_name("model", model)
    problem = d.make_problem(state, task, model)
    from unified_planning.engines import PlanGenerationResultStatus as S

    factory = d.env.factory
    planners = [n for n in factory.engines if factory.engine(n).is_oneshot_planner()]
    if engine not in planners:
        if engine == DEFAULT_ENGINE:
            raise PlannerMissingError("up-fast-downward")
        raise UnknownNameError("planning engine", engine, planners)
    t0 = time.perf_counter()
    chosen = (_private_fast_downward()() if engine == DEFAULT_ENGINE
              else d.env.factory.OneshotPlanner(name=engine))
    with _quiet(), chosen as planner:
        result = planner.solve(problem, timeout=timeout_s)
    dt = time.perf_counter() - t0
    if result.status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY):
        return d.from_up_plan(result.plan, task, model, engine=engine, time_s=dt)
    if result.status == S.TIMEOUT:
        raise PlannerTimeoutError(task, model, timeout_s)
    if result.status in (S.UNSOLVABLE_PROVEN, S.UNSOLVABLE_INCOMPLETELY):
        raise NoPlanError(task, model, state, proven=result.status == S.UNSOLVABLE_PROVEN)
    errors = [m.message.strip() for m in result.log_messages or () if m.message.strip()]
    last = errors[-1].splitlines()[-1] if errors else "no message"
    raise PlanningError(
        f"the planner {engine} failed on {task} for {model} ({result.status.name}: {last}); "
        f"check the domain file {d.path}"
    )


def validate(
    plan: Plan, state: State, task: str, model: str, *, domain: Domain | None = None
) -> None:
    """Check with Unified Planning's sequential plan validator that ``plan`` runs from
    ``state`` and reaches ``task-completed(task, model)``.

    Raises:
        InvalidPlanError: a step cannot run (its unmet preconditions are listed) or the
            goal is not reached.
    """
    d = domain or default_domain()
    task, model = d.check_name("task", task), d.check_name("model", model)
    problem = d.make_problem(state, task, model)
    from unified_planning.engines import ValidationResultStatus

    with _quiet(), d.env.factory.PlanValidator(name="sequential_plan_validator") as v:
        result = v.validate(problem, d.to_up_plan(plan))
    if result.status == ValidationResultStatus.VALID:
        return
    # Name the first step that cannot run and why, from our own grounding (the
    # validator's verdict decides; this only explains it).
    s = state
    for i, a in enumerate(plan.actions):
        if not holds(a.pre, s):
            raise InvalidPlanError(task, model, i, f"step {i} {a} needs {unmet(a.pre, s)}")
        s = apply(a, s)
    reason = getattr(result, "reason", None)
    raise InvalidPlanError(
        task,
        model,
        None,
        f"the goal (task-completed {task} {model}) is not reached"
        + (f" ({reason.name.lower()})" if reason is not None else ""),
    )
