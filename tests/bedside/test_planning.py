"""The bedside planning layer: the adl domain of original_system.md §8, Fast Downward's
plans from it, and our grounding checked against Unified Planning's own simulator."""

from __future__ import annotations

import collections
import itertools
import sys

import pytest

pytest.importorskip("unified_planning")
pytest.importorskip("up_fast_downward")

from hypothesis import given, seed, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from taskcentric.bedside import planning as P  # noqa: E402
from taskcentric.errors import (  # noqa: E402
    InvalidInputError,
    MissingDependencyError,
    PlanningError,
    UnknownNameError,
)
from taskcentric.tasks.spec import list_tasks  # noqa: E402

DOFS = ("bed", "spine")
MODELS = ("autobed", "wheelchair")

# The §8 table, written out: parameters, precondition (+ true, - false) and effects
# (+ add, - delete); "?d*" stands for every dof, "?m*" for every model (the forall).
TABLE = {
    "find_tag": ("m", ["-found-tag ?m"], ["+found-tag ?m"]),
    "check_occupancy": ("m", [], ["+occupied ?m"]),
    "register_head": ("m", ["+found-tag ?m", "-head-registered ?m"], ["+head-registered ?m"]),
    "track_tag": ("m", ["+found-tag ?m"], ["+is-tracking-tag ?m"]),
    "move_back": ("m", ["+too-close ?m"], ["-too-close ?m"]),
    "call_base_selection": (
        "tm",
        ["+head-registered ?m", "+occupied ?m", "+is-tracking-tag ?m", "-too-close ?m"],
        ["+base-selected ?t ?m"],
    ),
    "configure_model_robot": (
        "tm",
        ["+found-tag ?m", "+base-selected ?t ?m", "-too-close ?m"],
        ["+configured ?d* ?t ?m", "+arm-home ?t ?m"],
    ),
    "move_robot": (
        "tm",
        ["+base-selected ?t ?m", "+configured ?d* ?t ?m", "-too-close ?m", "+is-tracking-tag ?m"],
        ["+base-reached ?t ?m"],
    ),
    "stop_tracking": ("", [], ["-is-tracking-tag ?m*"]),
    "move_arm": (
        "tm",
        # + base-reached: our one change to the original (see the domain file's header)
        ["-is-tracking-tag ?m", "+base-selected ?t ?m", "+arm-home ?t ?m", "+base-reached ?t ?m"],
        ["+arm-reached ?t ?m"],
    ),
    "do_task": (
        "tm",
        ["+base-selected ?t ?m", "+base-reached ?t ?m", "+arm-reached ?t ?m"],
        ["+task-completed ?t ?m"],
    ),
}
PREDICATES = {
    "configured": ("dof", "task", "model"),
    "head-registered": ("model",),
    "occupied": ("model",),
    "found-tag": ("model",),
    "is-tracking-tag": ("model",),
    "base-selected": ("task", "model"),
    "base-reached": ("task", "model"),
    "arm-reached": ("task", "model"),
    "task-completed": ("task", "model"),
    "arm-home": ("task", "model"),
    "too-close": ("model",),
}
ORIGINAL_TASKS = {
    "wiping_mouth", "scratching", "blanket", "forehead",
    "feeding", "bathing", "dressing", "shaving",
}  # fmt: skip


def _expand(literals: list[str], t: str, m: str) -> dict[bool, set[tuple[str, ...]]]:
    out: dict[bool, set[tuple[str, ...]]] = {True: set(), False: set()}
    for lit in literals:
        sign, (pred, *args) = lit[0] == "+", lit[1:].split()
        choices = [
            DOFS if a == "?d*" else MODELS if a == "?m*" else [{"?t": t, "?m": m}[a]] for a in args
        ]
        for combo in itertools.product(*choices):
            out[sign].add((pred, *combo))
    return out


@pytest.fixture(scope="module")
def domain() -> P.Domain:
    return P.default_domain()


@pytest.fixture(scope="module")
def initial_plans(domain: P.Domain) -> dict[str, P.Plan]:
    """Fast Downward's plan for every task constant from the original's init state."""
    return {t: P.plan(P.INITIAL_STATE, t, "autobed") for t in domain.tasks}


# ----------------------------------------------------------------- the domain


def test_domain_has_the_section_8_types_constants_and_predicates(domain: P.Domain) -> None:
    assert domain.name == "adl"
    assert domain.predicates == PREDICATES
    assert domain.objects_of("dof") == DOFS
    assert domain.objects_of("tag") == ("bed_tag",)
    assert domain.models == MODELS
    assert set(domain.objects_of("physobj")) == {"bed", "spine", "bed_tag"}
    assert set(domain.objects_of("params")) == set(domain.tasks) | set(MODELS)
    assert ORIGINAL_TASKS <= set(domain.tasks)
    kind = domain.make_problem(P.State(), "feeding", "autobed").kind
    for feature in ("NEGATIVE_CONDITIONS", "UNIVERSAL_CONDITIONS", "FORALL_EFFECTS"):
        assert feature in kind.features, feature  # kept as in the original, not compiled


def test_menu_tasks_are_built_in_tasks_and_domain_constants(domain: P.Domain) -> None:
    assert len(MENU_VALUES := set(P.MENU_TASKS.values())) == 8
    assert MENU_VALUES <= set(list_tasks())
    assert MENU_VALUES <= set(domain.tasks)
    assert set(domain.tasks) == ORIGINAL_TASKS | MENU_VALUES  # no task constant unaccounted


@pytest.mark.parametrize("t, m", [("feeding", "autobed"), ("scratching", "wheelchair")])
def test_domain_actions_match_the_section_8_table(domain: P.Domain, t: str, m: str) -> None:
    assert set(domain.action_params) == set(TABLE)
    for name, (params, pre, eff) in TABLE.items():
        args = [{"t": t, "m": m}[c] for c in params]
        g = domain.ground(name, args)
        want_pre, want_eff = _expand(pre, t, m), _expand(eff, t, m)
        assert g.pre.positive == want_pre[True], name
        assert g.pre.negative == want_pre[False], name
        assert g.add == want_eff[True], name
        assert g.delete == want_eff[False], name


def test_every_action_grounds_over_typed_arguments(domain: P.Domain) -> None:
    n_tasks = len(domain.tasks)
    counts = collections.Counter(g.name for g in domain.ground_actions())
    assert counts["stop_tracking"] == 1
    assert counts["find_tag"] == len(MODELS)
    assert counts["do_task"] == n_tasks * len(MODELS)
    assert len(domain.atoms()) == 2 * n_tasks * 2 + 5 * n_tasks * 2 + 5 * 2


# ------------------------------------------------------------------- planning


def _shortest_length(domain: P.Domain, state: P.State, task: str, model: str) -> int:
    """Breadth-first search over the actions that can matter to this goal."""
    actions = [
        g for g in domain.ground_actions()
        if set(g.args) <= {task, model}
    ]  # fmt: skip
    goal = ("task-completed", task, model)
    seen, frontier, depth = {state}, [state], 0
    while frontier:
        if any(goal in s for s in frontier):
            return depth
        nxt = []
        for s in frontier:
            for a in actions:
                if P.holds(a.pre, s) and (s2 := P.apply(a, s)) not in seen:
                    seen.add(s2)
                    nxt.append(s2)
        frontier, depth = nxt, depth + 1
    raise AssertionError("unreachable")


def test_plans_from_the_original_init_move_back_then_end_with_the_task(
    domain: P.Domain, initial_plans: dict[str, P.Plan]
) -> None:
    needs_clear = {n for n, (_, pre, _) in TABLE.items() if "-too-close ?m" in pre}
    for task, p in initial_plans.items():
        assert p.task == task and p.model == "autobed"
        assert p.actions[-1].name == "do_task" and p.actions[-1].args == (task, "autobed")
        assert p.names.count("move_back") == 1
        first_clear = min(i for i, n in enumerate(p.names) if n in needs_clear)
        assert p.names.index("move_back") < first_clear, p.names
        # every action of the domain is needed once from this state: the plan is minimal
        assert sorted(p.names) == sorted(TABLE), p.names
        assert len(p) == _shortest_length(domain, P.INITIAL_STATE, task, "autobed")


def test_every_plan_validates_and_runs_under_apply_and_holds(
    initial_plans: dict[str, P.Plan],
) -> None:
    for task, p in initial_plans.items():
        P.validate(p, P.INITIAL_STATE, task, "autobed")
        s = P.INITIAL_STATE
        for a in p:
            assert P.holds(a.pre, s), (task, str(a))
            s = P.apply(a, s)
            assert P.holds(a.post, s)
        assert ("task-completed", task, "autobed") in s


def test_a_found_and_tracked_tag_is_not_looked_for_again(domain: P.Domain) -> None:
    state = P.State([("found-tag", "autobed"), ("is-tracking-tag", "autobed")])
    p = P.plan(state, "wiping_mouth", "autobed")
    assert "find_tag" not in p.names and "track_tag" not in p.names
    assert "move_back" not in p.names  # not too close
    assert p.names[-1] == "do_task"
    P.validate(p, state, "wiping_mouth", "autobed")
    assert len(p) == _shortest_length(domain, state, "wiping_mouth", "autobed")


def test_mid_plan_state_plans_the_rest(domain: P.Domain, initial_plans: dict[str, P.Plan]) -> None:
    full = initial_plans["shaving"]
    s = P.INITIAL_STATE
    for a in full.actions[: full.names.index("configure_model_robot") + 1]:
        s = P.apply(a, s)
    rest = P.plan(s, "shaving", "autobed")
    assert rest.names == full.names[full.names.index("configure_model_robot") + 1 :]


def test_wheelchair_plans_too() -> None:
    p = P.plan(P.State([("too-close", "wheelchair")]), "feeding", "wheelchair")
    assert p.names[-1] == "do_task" and p.actions[-1].args == ("feeding", "wheelchair")
    assert all(set(a.args) <= {"feeding", "wheelchair"} for a in p)


def test_goal_already_reached_gives_an_empty_plan() -> None:
    state = P.State([("task-completed", "feeding", "autobed")])
    p = P.plan(state, "feeding", "autobed")
    assert len(p) == 0
    P.validate(p, state, "feeding", "autobed")


# --------------------------------------------------------------------- errors


def test_unreachable_goal_is_a_no_plan_error(tmp_path, domain: P.Domain) -> None:
    # In the adl domain every state reaches every goal; without move_back, a robot
    # too close to the bed cannot select a base, so the goal is unreachable.
    text = open(domain.path).read()
    start = text.index(" (:action move_back")
    end = text.index(" (:action call_base_selection")
    path = tmp_path / "adl_no_move_back.pddl"
    path.write_text(text[:start] + text[end:])
    d = P.Domain(str(path))
    with pytest.raises(P.NoPlanError, match="no plan completes feeding on autobed.*proved"):
        P.plan(P.INITIAL_STATE, "feeding", "autobed", domain=d)
    assert len(P.plan(P.State(), "feeding", "autobed", domain=d)) == 10


def test_planner_timeout_is_a_timeout_error() -> None:
    with pytest.raises(P.PlannerTimeoutError, match="within 0.0001 s.*larger timeout_s") as e:
        P.plan(P.INITIAL_STATE, "feeding", "autobed", timeout_s=1e-4)
    assert isinstance(e.value, TimeoutError) and isinstance(e.value, PlanningError)
    with pytest.raises(InvalidInputError, match="timeout_s"):
        P.plan(P.INITIAL_STATE, "feeding", "autobed", timeout_s=0)


def test_missing_planner_names_the_pip_line(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(UnknownNameError, match="planning engine = 'ff'.*fast-downward"):
        P.plan(P.INITIAL_STATE, "feeding", "autobed", engine="ff")
    engines = P.default_domain().env.factory.engines
    monkeypatch.setattr(type(P.default_domain().env.factory), "engines", [
        n for n in engines if n != "fast-downward"
    ])  # fmt: skip
    with pytest.raises(P.PlannerMissingError, match=r"pip install 'taskcentric\[planning\]'"):
        P.plan(P.INITIAL_STATE, "feeding", "autobed")
    monkeypatch.setitem(sys.modules, "unified_planning.shortcuts", None)
    with pytest.raises(MissingDependencyError, match="unified-planning is needed"):
        P._up()


def test_invalid_plans_are_refused_with_the_failing_step(initial_plans: dict[str, P.Plan]) -> None:
    p = initial_plans["feeding"]
    found = P.INITIAL_STATE.with_(("found-tag", "autobed"))  # find_tag needs it false
    i = p.names.index("find_tag")
    with pytest.raises(P.InvalidPlanError, match=rf"step {i} \(find_tag autobed\) needs"):
        P.validate(p, found, "feeding", "autobed")
    short = P.Plan("feeding", "autobed", p.actions[:-1])
    with pytest.raises(P.InvalidPlanError, match="goal .* is not reached") as e:
        P.validate(short, P.INITIAL_STATE, "feeding", "autobed")
    assert e.value.step is None
    with pytest.raises(P.InvalidPlanError, match="not valid"):
        P.validate(p, P.INITIAL_STATE, "shaving", "autobed")  # a plan for another goal


def test_bad_names_list_the_valid_ones() -> None:
    with pytest.raises(UnknownNameError, match="task = 'cooking'.*feeding"):
        P.plan(P.INITIAL_STATE, "cooking", "autobed")
    with pytest.raises(UnknownNameError, match="model = 'sofa'.*autobed, wheelchair"):
        P.make_problem(P.INITIAL_STATE, "feeding", "sofa")
    with pytest.raises(UnknownNameError, match="predicate = 'too-far'.*too-close"):
        P.make_problem(P.State([("too-far", "autobed")]), "feeding", "autobed")
    with pytest.raises(
        InvalidInputError,
        match=r"arguments of too-close = \('autobed', 'feeding'\).*1 argument \(model\)",
    ):
        P.make_problem(P.State([("too-close", "autobed", "feeding")]), "feeding", "autobed")
    with pytest.raises(InvalidInputError, match="argument feeding of.*autobed, wheelchair"):
        P.make_problem(P.State([("too-close", "feeding")]), "feeding", "autobed")


# ---------------------------------------------------------------- the problem


@pytest.mark.filterwarnings("ignore:'parseString' deprecated")  # UP's reader, pyparsing >= 3.3
def test_problem_pddl_reads_back_as_the_same_problem(tmp_path, domain: P.Domain) -> None:
    from unified_planning.io import PDDLReader

    state = P.State([("too-close", "autobed"), ("configured", "bed", "feeding", "autobed")])
    path = tmp_path / "p.pddl"
    path.write_text(P.problem_pddl(state, "FEEDING", "AUTOBED"))
    read = PDDLReader().parse_problem(domain.path, str(path))
    made = P.make_problem(state, "feeding", "autobed")
    true_in = lambda p: {str(k) for k, v in p.initial_values.items() if v.is_true()}  # noqa: E731
    assert true_in(read) == true_in(made) == {
        "too-close(autobed)", "configured(bed, feeding, autobed)"
    }  # fmt: skip
    assert [str(g) for g in read.goals] == [str(g) for g in made.goals]


def test_state_is_plain_data() -> None:
    s = P.State([("TOO-CLOSE", "AUTOBED")])
    assert s == P.INITIAL_STATE and hash(s) == hash(P.INITIAL_STATE)
    assert ("too-close", "autobed") in s
    assert s.with_(("occupied", "autobed")).without(("too-close", "autobed")) == P.State(
        [("occupied", "autobed")]
    )
    assert str(s) == "{(too-close autobed)}"
    with pytest.raises(InvalidInputError, match="a predicate name and its arguments"):
        P.State(["too-close autobed"])  # a string, not a tuple


# ------------------------------------- apply / holds against Unified Planning


@pytest.fixture(scope="module")
def simulator_parts(domain: P.Domain):
    # Two tasks and both models: enough for the forall effects and preconditions to
    # interact (stop_tracking clears both models; configure sets both dofs).
    tasks = ("feeding", "scratching")
    atoms = [a for a in domain.atoms() if set(a[1:]) - set(DOFS) <= set(tasks) | set(MODELS)]
    actions = [g for g in domain.ground_actions() if set(g.args) <= set(tasks) | set(MODELS)]
    return tasks, atoms, actions


@seed(20250611)
@settings(max_examples=150, deadline=None, database=None)
@given(data=st.data())
def test_apply_and_holds_agree_with_the_up_simulator(domain: P.Domain, simulator_parts, data):
    tasks, atoms, actions = simulator_parts
    state = P.State(data.draw(st.sets(st.sampled_from(atoms), max_size=12)))
    steps = data.draw(st.lists(st.sampled_from(actions), min_size=1, max_size=25))
    problem = domain.make_problem(state, tasks[0], "autobed")
    fluent_of = {a: domain.up_atom(a) for a in atoms}
    with domain.env.factory.SequentialSimulator(problem=problem) as sim:
        up_state = sim.get_initial_state()
        for g in steps:
            up = domain.up_action(g)
            applicable = sim.is_applicable(up_state, up.action, up.actual_parameters)
            assert P.holds(g.pre, state) == applicable, g
            if applicable:
                state = P.apply(g, state)
                up_state = sim.apply(up_state, up.action, up.actual_parameters)
                up_true = {a for a, f in fluent_of.items() if up_state.get_value(f).is_true()}
                assert state.atoms == up_true, g
                assert P.holds(g.post, state)
            else:
                assert P.unmet(g.pre, state)


def _last_step(task: str) -> tuple[str, ...]:
    return P.plan(P.INITIAL_STATE, task, "autobed").actions[-1].args


def test_planners_running_at_once_in_one_folder_keep_their_own_files(tmp_path, monkeypatch):
    """Fast Downward's translator writes ``output.sas`` in the working folder unless told
    otherwise: two plans at once in one folder (two test workers, a sweep's processes)
    then read each other's. Each plan must be its own task's."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    monkeypatch.chdir(tmp_path)
    tasks = list(P.MENU_TASKS.values())[:4] * 4
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=4, mp_context=ctx) as ex:
        last = list(ex.map(_last_step, tasks))
    assert last == [(t, "autobed") for t in tasks]
    assert not (tmp_path / "output.sas").exists()
