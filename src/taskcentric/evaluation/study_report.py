"""The Chapter 2 study's ``report.md``: every sentence from the report's own tables.

A sentence that states a number, a comparison or an ordering is computed from
the rows and pooled figures the report prints (or, for the leading table, from
the ``pooled.json`` and ``results.csv`` of the confirmation runs beside it); an
explanation of a difference from the dissertation is printed only when the
difference it explains is there (issue 22, deliverable 5). The report opens with
the run's role in the confirmation protocol (:mod:`taskcentric.protocol`), the
confirmation runs' figures with the development figure beside them, and how the
default method's figure was reached (:data:`DESIGN_HISTORY`, deliverable 6).

:func:`report_markdown` is pure apart from reading the room files (the error
model's sigmas), the folders beside ``out`` and the source's git commit; the
study (:mod:`taskcentric.evaluation.study`) writes its result.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from taskcentric import __version__, protocol
from taskcentric.evaluation.methods import METHODS
from taskcentric.toc import TOC_METHODS

STUDY = "chapter2"
DEFAULT_METHOD = TOC_METHODS[0]  # toc_robust
# pooled Monte Carlo success in the dissertation (2.4.2)
DISSERTATION_POOLED = {"toc": 0.906, "ik": 0.504, "capability_map": 0.435,
                       "capability_map_collision": 0.589}
# per-task success the dissertation's text states (the rest is only in its Fig. 2.8/2.9)
DISSERTATION_STATED = {("bed", "shaving", "toc"): 1.0, ("bed", "cleaning_arms", "toc"): 1.0}
# issue 22's targets for the default method on every confirmation seed
POOLED_TARGET = 0.93
PAIR_TARGET = 0.85
HEADING_LEVER_M = 0.8  # a goal's distance from the base in the heading-error example [m]
ALPHA = 0.05  # a per-pair difference counts as significant below this p


@dataclass(frozen=True)
class DesignChange:
    """A change to the default method made after looking at this study's results.

    Attributes:
        change: what changed, in words.
        commit: the commit that made (or, for a measured design, recorded) it.
        before: the default method's pooled success before, with the method's name.
        after: the same after.
        source: where the two figures are recorded in the history.
    """

    change: str
    commit: str
    before: str
    after: str
    source: str


DESIGN_HISTORY: tuple[DesignChange, ...] = (
    DesignChange("The end effector checked against exact twins of the person's geoms, the "
                 "rest of the arm against the inflated person (knee goals were out of reach "
                 "in the optimization model)", "27a5528",
                 "TOC (the default then) 73.4 %", "TOC 74.9 %",
                 "reports of f2a3b00 (rows of c93b0f2) and b356858 (rows of c5900cb)"),
    DesignChange("toc_robust, first version (issue 4): sets ranked by the expected TOC score "
                 "over 8 error draws on the inflated models, chosen on 64 held-out draws",
                 "c5900cb, 2e8cd8b", "TOC 74.9 %", "toc_robust 88.9 % (497 s per pair)",
                 "report of b356858"),
    DesignChange("The person's cross-sections calibrated against the original's mesh "
                 "extents (thigh goals of cleaning legs 5.0 cm off the skin, were 2.1)",
                 "c922bc5", "toc_robust 88.9 %, TOC 74.9 %",
                 "TOC 83.0 % (toc_robust not re-run alone: design A is its next figure)",
                 "reports of b356858 and 50a567e"),
    DesignChange("toc_robust design A: TOC's candidates screened and refined for success "
                 "on the exact models, draws of the true error model (measured, not shipped)",
                 "56ed1d1", "toc_robust 88.9 % (issue 4's, before the calibration)",
                 "95.9 % (lowest pair 86.0 %)", "docs/benchmarks/bench_robust_designA.json"),
    DesignChange("toc_robust design B: the same on draws with the sigmas x 1.5 (measured, "
                 "not shipped)", "56ed1d1", "95.9 % (A)", "96.4 % (lowest pair 69.5 %)",
                 "docs/benchmarks/bench_robust_designB.json"),
    DesignChange("toc_robust design C: A and B as two chains, the set chosen on 128 held-out "
                 "draws; the default method since", "aad8532", "96.4 % (B)",
                 "97.9 % (lowest pair 87.5 %)",
                 "docs/benchmarks/bench_robust_designC.json; report of 50a567e"),
)
"""Chapter 2's history: every figure from development seed 0, paper budget, 200 trials,
the dissertation's error model, as the commits' reports and benchmark JSON record it."""


class PairFigure(NamedTuple):
    env: str
    task: str
    success: float


class Targets(NamedTuple):
    """Issue 22's targets on one run; None where the run has no figure for it."""

    pooled_met: bool | None
    every_pair_met: bool | None


class Spread(NamedTuple):
    pair: tuple[str, str]
    seeds: list[int]
    values: list[float]


@dataclass(frozen=True)
class RunFigures:
    """One run's headline figures: this run's, or a folder's beside it.

    Attributes:
        label: "development", "confirmation" or "unregistered".
        seed: the run's ``--seed``.
        folder: the folder's name ("this run" for the report's own).
        found: whether the run's figures were there (a registered run not run yet is not).
        note: why not, or what the run is.
        default_pooled: the default method's pooled success, dissertation's error model.
        default_pooled_original: the same under the original code's error model.
        default_pairs: the default method's success per (room, task).
        toc_pooled: TOC's (the dissertation's method) pooled success.
        toc_pairs: TOC's success per (room, task).
    """

    label: str
    seed: int
    folder: str
    found: bool = True
    note: str = ""
    default_pooled: float | None = None
    default_pooled_original: float | None = None
    default_pairs: Mapping[tuple[str, str], float] | None = None
    toc_pooled: float | None = None
    toc_pairs: Mapping[tuple[str, str], float] | None = None

    @property
    def lowest_pair(self) -> PairFigure | None:
        """The default method's lowest pair, the first of a tie."""
        if not self.default_pairs:
            return None
        (env, task), v = min(sorted(self.default_pairs.items()), key=lambda kv: kv[1])
        return PairFigure(env, task, v)

    def targets(self) -> Targets:
        """Pooled >= POOLED_TARGET and every pair >= PAIR_TARGET."""
        low = self.lowest_pair
        return Targets(
            None if self.default_pooled is None else self.default_pooled >= POOLED_TARGET,
            None if low is None else low.success >= PAIR_TARGET)


def run_figures(rows: Sequence[Mapping[str, Any]], pooled: Mapping[str, Mapping[str, Any]], *,
                label: str, seed: int, folder: str, note: str = "") -> RunFigures:
    """The headline figures of a run's rows (results.csv's or the store's) and pooled figures."""
    def pairs(method: str) -> dict[tuple[str, str], float] | None:
        got = {(r["env"], r["task"]): float(r["success_rate"]) for r in rows
               if r["method"] == method}
        return got or None

    d, t = pooled.get(DEFAULT_METHOD) or {}, pooled.get("toc") or {}
    return RunFigures(label, seed, folder, True, note, d.get("success_rate"),
                      d.get("success_original_code"), pairs(DEFAULT_METHOD),
                      t.get("success_rate"), pairs("toc"))


def read_run_figures(folder: Path, *, label: str, seed: int, note: str = "") -> RunFigures:
    """A study folder's headline figures from its ``pooled.json`` and ``results.csv``;
    ``found=False`` saying what is missing when it has not (or not yet) written them."""
    try:
        pooled = json.loads((folder / "pooled.json").read_text())
        with open(folder / "results.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    except FileNotFoundError as e:
        return RunFigures(label, seed, folder.name, False, f"no {Path(e.filename).name} yet")
    except (OSError, ValueError) as e:
        return RunFigures(label, seed, folder.name, False, f"unreadable ({e})")
    return run_figures(rows, pooled, label=label, seed=seed, folder=folder.name, note=note)


def headline_runs(out: Path, seed: int, this: RunFigures) -> list[RunFigures]:
    """The registered confirmation runs, oldest first, then the development run: this run
    in its place (or at the end if unregistered), the others read from beside ``out``."""
    p = protocol.protocol(STUDY)
    found = {c.seed: f for c, f in protocol.confirmation_folders(STUDY, out)}
    runs = []
    for c in p.confirmations:
        if c.seed == seed:
            runs.append(this)
        elif c.seed in found:
            runs.append(read_run_figures(found[c.seed], label="confirmation", seed=c.seed,
                                         note=c.note))
        else:
            runs.append(RunFigures("confirmation", c.seed, c.folder, False,
                                   "not found beside this folder"))
    dev = out.resolve().parent / p.development_folder
    if seed in p.development_seeds:
        runs.append(this)
    elif dev.is_dir() and dev.resolve() != out.resolve():
        runs.append(read_run_figures(dev, label="development", seed=p.development_seeds[0]))
    if this.label == "unregistered":
        runs.append(this)
    return runs


# ---------------------------------------------------------------------- formatting
def pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.1f} %"


def pval(v: float | None) -> str:
    return "-" if v is None else f"{v:.2g}"


def points(v: float) -> str:
    return f"{100 * v:+.1f} points"


def _change(m: str, before: float, after: float) -> str:
    return f"{m} ({100 * before:+.1f} -> {100 * after:+.1f} points)"


def _pair(env: str, task: str) -> str:
    return f"{task} in the {env}"


def _met(v: bool | None) -> str:
    return "-" if v is None else ("met" if v else "**not met**")


def wilson_interval(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """The 95 % Wilson score interval of a proportion (``(nan, nan)`` for no trials):
    unlike mean +- sd of 0/1 outcomes it stays inside [0, 1] and is not empty at 0 or 1."""
    if trials <= 0:
        return float("nan"), float("nan")
    p = successes / trials
    d = 1 + z * z / trials
    c = (p + z * z / (2 * trials)) / d
    h = z * np.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / d
    return float(max(0.0, c - h)), float(min(1.0, c + h))


def _within(outcomes: Sequence[Any], ref: float) -> bool:
    """Whether ``ref`` lies in the 95 % Wilson interval of these 0/1 outcomes."""
    lo, hi = wilson_interval(int(np.sum(outcomes)), len(outcomes))
    return bool(lo <= ref <= hi)


def _ordered(figures: Sequence[tuple[str, float]]) -> str:
    """'a 90.0 % > b 80.0 % = c 80.0 %' (best first; '=' where the printed figures tie)."""
    ranked = sorted(figures, key=lambda kv: -kv[1])
    text = f"{ranked[0][0]} {pct(ranked[0][1])}"
    for (_, prev), (m, v) in zip(ranked, ranked[1:], strict=False):
        text += f" {'=' if pct(prev) == pct(v) else '>'} {m} {pct(v)}"
    return text


# ---------------------------------------------------------------------- the report
def report_markdown(
    rows: Sequence[Mapping[str, Any]],
    pooled: Mapping[str, Mapping[str, Any]],
    *,
    out: Path,
    budget: str,
    trials: int,
    seed: int,
    figs: Mapping[str, str] | None = None,
    maps: Mapping[str, str] | None = None,
    extras: Mapping[str, Any] | None = None,
    robustness_grid: tuple[float, float] = (0.35, 0.05),
    store_note: str | None = None,
    commit: str | None = None,
) -> str:
    """The text of ``report.md`` from the study's rows (sorted, with per-trial outcomes and
    p-values) and pooled figures. ``out`` is the study's folder (the confirmation runs are
    looked for beside it); ``robustness_grid`` the maps' (half range, step) [m];
    ``store_note`` a sentence on where the rows were read from; ``commit`` the source's
    commit (looked up when None)."""
    if commit is None:
        from taskcentric.provenance import source_commit  # a git call: only when rendering

        commit = source_commit()
    figs, maps, extras = figs or {}, maps or {}, extras or {}
    order = {m: i for i, m in enumerate(METHODS)}
    label = protocol.role(STUDY, seed)
    this = run_figures(rows, pooled, label=label, seed=seed, folder="this run")
    runs = headline_runs(Path(out), seed, this)
    lines = [f"# Chapter 2 study: TOC against the baselines ({budget} budget)", "",
             _role_line(label, seed, commit, store_note), "",
             f"taskcentric {__version__}; {trials} Monte Carlo trials per (room, task, "
             f"method), seed {seed}; exact test models; p: Wilcoxon rank-sum test of per-trial "
             f"success. {_error_model_text(rows)}.", ""]
    lines += _confirmation_section(runs, this)
    lines += _history_section(this)
    lines += _pooled_section(rows, pooled, order)
    for env in sorted({r["env"] for r in rows}):
        lines += _env_section(env, [r for r in rows if r["env"] == env], figs.get(env), trials)
    lines += _differences(rows, pooled, runs)
    if extras.get("correlation"):
        c = extras["correlation"]
        lines += ["## TOC score vs accuracy (Fig. 2.13)", "",
                  f"{len(c['scores'])} configurations reaching every goal of wiping the mouth "
                  f"in the bed (found among {c['sampled']} uniform samples), TOC score vs "
                  f"Monte Carlo accuracy: Pearson r = {c['pearson']:.2f}, Spearman = "
                  f"{c['spearman']:.2f}.", "", f"![correlation]({c['figure']})", ""]
    if extras.get("wall") and extras["wall"][0] is not None:
        lines += _wall_section(*extras["wall"])
    if maps:
        shown = sorted({k.split("|")[2] for k in maps}, key=lambda m: order.get(m, 99))
        half, step = robustness_grid
        lines += ["## Robustness maps (Fig. 2.10-2.12)", "",
                  f"Goals reached by the configurations of {' and '.join(shown)} as the "
                  f"person's position moves (+-{half:.2f} m, {100 * step:.0f} cm grid, exact "
                  "models, no robot error).", ""]
        lines += [f"![{k}]({v})" for k, v in sorted(maps.items())] + [""]
    return "\n".join(lines)


def _role_line(label: str, seed: int, commit: str, store_note: str | None) -> str:
    p = protocol.protocol(STUDY)
    if label == "development":
        text = (f"**Development run** (seed {seed}): looked at while the method was "
                "designed, so its figures are not the headline; the confirmation runs' "
                "below are")
    elif label == "confirmation":
        c = next(c for c in p.confirmations if c.seed == seed)
        text = (f"**Confirmation run** (seed {seed}, {c.note}): the method frozen at commit "
                f"{c.frozen_at}, run once and reported whatever it shows")
    else:
        text = (f"**Unregistered run** (seed {seed}): neither a development nor a "
                "confirmation seed of this study")
    return (text + f" (docs/PROTOCOL.md). Report written at commit {commit}."
            + (f" {store_note}" if store_note else ""))


def _error_model_text(rows: Sequence[Mapping[str, Any]]) -> str:
    """The two error models as the room files and ERROR_MODELS give them."""
    from taskcentric.models.room import load_room
    from taskcentric.toc.montecarlo import ERROR_MODELS  # imports MuJoCo: only when rendering

    def sd(name: str, v: float, angular: bool) -> str:
        short = name.removeprefix("person/").removeprefix("offset_")
        return f"{short} {math.degrees(v):g} deg" if angular else f"{short} {100 * v:g} cm"

    parts = []
    for env in sorted({r["env"] for r in rows}):
        room = load_room(env)
        person = ", ".join(sd(n, p.sigma, p.angular) for n, p in room.parameters.items()
                           if p.role == "uncontrollable" and p.sigma)
        err = room.robot.error
        base = ", ".join(sd(k, err[k], k == "theta").replace("theta", "yaw")
                         for k in ("x", "y", "theta") if err.get(k))
        parts.append(f"{env}: person {person}; robot base {base or 'none'}")
    orig = ERROR_MODELS["original_code"]
    changes = ([] if orig["base_error"] else ["no robot base error"]) + [
        f"person {sd(n, v, True)} where the room has one"
        for n, v in orig["person_sigma"].items()]
    return ("Error model of dissertation 2.4.2 (" + " / ".join(parts) + "). *Original code's "
            "error model*: the same configurations and trial seeds with the error the "
            f"original's Monte Carlo code drew ({', '.join(changes)}; original_system.md §7)")


def _confirmation_section(runs: Sequence[RunFigures], this: RunFigures) -> list[str]:
    conf = [r for r in runs if r.label == "confirmation"]
    frozen = sorted({c.frozen_at for c in protocol.protocol(STUDY).confirmations})
    lines = ["## Confirmation runs", "",
             f"The default method ({DEFAULT_METHOD}) on the confirmation seeds, the method "
             f"frozen at {', '.join(frozen)}; the development seed's figures beside them. "
             f"Targets: pooled >= {pct(POOLED_TARGET)} and every pair >= {pct(PAIR_TARGET)} "
             "on each confirmation seed.", "",
             f"| run | seed | folder | {DEFAULT_METHOD} pooled | original code's error model "
             f"| lowest pair | TOC pooled | pooled >= {pct(POOLED_TARGET)} "
             f"| every pair >= {pct(PAIR_TARGET)} |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        if not r.found:
            lines.append(f"| {r.label} | {r.seed} | {r.folder} | {r.note} | | | | | |")
            continue
        low = r.lowest_pair
        low_text = "-" if low is None else f"{_pair(low.env, low.task)} {pct(low.success)}"
        pooled_ok, pair_ok = r.targets() if r.label == "confirmation" else Targets(None, None)
        lines.append(f"| {r.label} | {r.seed} | {r.folder} | {pct(r.default_pooled)} | "
                     f"{pct(r.default_pooled_original)} | {low_text} | "
                     f"{pct(r.toc_pooled)} | {_met(pooled_ok)} | {_met(pair_ok)} |")
    lines.append("")
    done = [r for r in conf if r.found and r.default_pooled is not None]
    if not done:
        lines += ["No confirmation run of the default method is here yet: this report's "
                  "figures are development figures only.", ""]
        return lines
    met = [r.targets() for r in done]  # (pooled, every pair) per seed
    dev = next((r for r in runs if r.label == "development" and r.found), None)
    text = (f"On the {len(done)} confirmation seed(s) found, {DEFAULT_METHOD} reaches "
            f"{', '.join(pct(r.default_pooled) for r in done)} pooled (seed "
            f"{', '.join(str(r.seed) for r in done)})")
    if dev is not None and dev.default_pooled is not None:
        mean = float(np.mean([r.default_pooled for r in done]))
        text += (f", against {pct(dev.default_pooled)} on the development seed "
                 f"({points(mean - dev.default_pooled)} on average)")
    text += (f"; the pooled target is met on {sum(bool(p) for p, _ in met)} of {len(done)}, "
             f"every pair >= {pct(PAIR_TARGET)} on {sum(bool(q) for _, q in met)} of "
             f"{len(done)}.")
    return lines + [text, ""]


def _history_section(this: RunFigures) -> list[str]:
    lines = ["## How this figure was reached", "",
             "Each change to the default method made after looking at this study's results, "
             "with the pooled success before and after it (development seed 0, paper budget, "
             "200 trials, the dissertation's error model; from the commits' reports and "
             "benchmark JSON).", "",
             "| change | commit | before | after | recorded in |", "|---|---|---|---|---|"]
    lines += [f"| {h.change} | {h.commit} | {h.before} | {h.after} | {h.source} |"
              for h in DESIGN_HISTORY]
    if this.default_pooled is not None:
        lines += ["", f"This run (seed {this.seed}, {this.label}): {DEFAULT_METHOD} "
                      f"{pct(this.default_pooled)} pooled."]
    return lines + [""]


def _pooled_section(rows: Sequence[Mapping[str, Any]], pooled: Mapping[str, Mapping[str, Any]],
                    order: Mapping[str, int]) -> list[str]:
    has_robust = DEFAULT_METHOD in pooled
    lines = ["## Pooled", "",
             "| method | pairs | success | dissertation | success, original code's error model "
             "| accuracy | p vs TOC" + (" | p vs TOC robust" if has_robust else "")
             + " | mean seconds |",
             "|---|---|---|---|---|---|---|" + ("---|" if has_robust else "") + "---|"]
    for m in sorted(pooled, key=lambda m: order[m]):
        p = pooled[m]
        lines.append(
            f"| {m} | {p['pairs']} | {pct(p['success_rate'])} | "
            f"{pct(DISSERTATION_POOLED.get(m))} | {pct(p.get('success_original_code'))} | "
            f"{pct(p['accuracy_mean'])} | {pval(p.get('p_value_vs_toc'))}"
            + (f" | {pval(p.get('p_value_vs_toc_robust'))}" if has_robust else "")
            + f" | {p['seconds_mean']:.1f} |")
    lines.append("")
    if pooled:
        lines.append("Ordered by pooled success: "
                     + _ordered([(m, p["success_rate"]) for m, p in pooled.items()]) + ".")
    ours = [m for m in sorted(DISSERTATION_POOLED, key=lambda m: -DISSERTATION_POOLED[m])
            if m in pooled]
    if len(ours) > 1:
        here = sorted(ours, key=lambda m: -pooled[m]["success_rate"])
        same = here == ours
        lines.append(f"The dissertation orders these {len(ours)} methods {' > '.join(ours)}; "
                     f"here {' > '.join(here)} ("
                     + ("the dissertation's order" if same else "not the dissertation's order")
                     + ").")
    lines += _default_vs_toc(rows, pooled)
    lines += ["", "The dissertation pools 17 pairs (9 bed tasks, 8 wheelchair tasks). Its "
              "times per task (OpenRAVE, 2017 hardware): IK solver 6 min, capability map with "
              "collision 34 min, TOC 70 min; ours are in the seconds column, per method and "
              "per pair below.", ""]
    return lines


def _default_vs_toc(rows: Sequence[Mapping[str, Any]],
                    pooled: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """The default method against the dissertation's TOC, and its lowest pairs."""
    mine = [r for r in rows if r["method"] == DEFAULT_METHOD]
    if not mine:
        return []
    lines = []
    toc = {(r["env"], r["task"]): r for r in rows if r["method"] == "toc"}
    if "toc" in pooled:
        diff = pooled[DEFAULT_METHOD]["success_rate"] - pooled["toc"]["success_rate"]
        word = "above" if diff > 0 else "below" if diff < 0 else "level with"
        lower = [r for r in mine if (r["env"], r["task"]) in toc
                 and r["success_rate"] < toc[(r["env"], r["task"])]["success_rate"]]
        sig = [r for r in lower if (r.get("p_value_vs_toc") or 1.0) < ALPHA]
        p = pooled[DEFAULT_METHOD].get("p_value_vs_toc")
        text = (f"The default method, {DEFAULT_METHOD}, is {word} TOC by "
                f"{abs(100 * diff):.1f} points pooled (p = {pval(p)}"
                + ("" if p is None or p < ALPHA else f", not significant at {ALPHA:g}")
                + f"); it is below TOC on {len(lower)} of {len(mine)} pairs")
        if lower:
            text += (": " + ", ".join(f"{_pair(r['env'], r['task'])} {pct(r['success_rate'])} "
                                      f"against {pct(toc[(r['env'], r['task'])]['success_rate'])}"
                                      for r in lower)
                     + f" (p < {ALPHA:g} on {len(sig)} of them)")
        lines.append(text + ".")
    low = min(mine, key=lambda r: r["success_rate"])
    below = [r for r in mine if r["success_rate"] < PAIR_TARGET]
    lines.append(f"{DEFAULT_METHOD}'s lowest pair: {_pair(low['env'], low['task'])}, "
                 f"{pct(low['success_rate'])}; pairs below {pct(PAIR_TARGET)}: "
                 + (f"{len(below)} of {len(mine)} ("
                    + ", ".join(f"{_pair(r['env'], r['task'])} {pct(r['success_rate'])}"
                                for r in below) + ")" if below else "none") + ".")
    return lines


def _env_section(env: str, rows: Sequence[Mapping[str, Any]], fig: str | None,
                 trials: int) -> list[str]:
    lines = [f"## {env}", "",
             "| task | method | configs | success | success, original code's error model "
             "| accuracy (sd) | p vs TOC | seconds |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        orig = r.get("success_original_code")
        lines.append(f"| {r['task']} | {r['method']} | {r['n_configs']} | "
                     f"{pct(r['success_rate'])} | "
                     f"{pct(float(np.mean(orig)) if orig else None)} | "
                     f"{100 * r['accuracy_mean']:.1f} % ({100 * r['accuracy_std']:.1f}) | "
                     f"{pval(r.get('p_value_vs_toc'))} | {r['seconds']:.1f} |")
    if fig:
        lines += ["", f"![{env}]({fig})", "",
                  f"Success per task and method in the {env}; the bars are 95 % Wilson "
                  f"score intervals of each rate over its {trials} trials."]
    return lines + [""]


def _pooled_outcomes(rows: Sequence[Mapping[str, Any]], method: str, field: str) -> list[Any]:
    return [v for r in rows if r["method"] == method for v in (r.get(field) or ())]


def _differences(rows: Sequence[Mapping[str, Any]], pooled: Mapping[str, Mapping[str, Any]],
                 runs: Sequence[RunFigures]) -> list[str]:
    """Where and by how much we differ from the dissertation; each explanation printed only
    when the difference it explains is in these figures."""
    from taskcentric.toc.montecarlo import ERROR_MODELS  # imports MuJoCo: only when rendering

    lines = ["## Differences from the dissertation", ""]
    closer, wider, remaining = [], [], []
    for m, diss in DISSERTATION_POOLED.items():
        if m not in pooled:
            continue
        p = pooled[m]
        stated = _pooled_outcomes(rows, m, "success")
        orig_trials = _pooled_outcomes(rows, m, "success_original_code")
        gap = p["success_rate"] - diss
        inside = bool(stated) and _within(stated, diss)
        text = (f"- {m}: {pct(p['success_rate'])} against {pct(diss)} ({points(gap)}"
                + (", the dissertation's figure within our 95 % interval" if inside else "")
                + ")")
        orig = p.get("success_original_code")
        if orig is not None and orig_trials:
            gap_o = orig - diss
            inside_o = _within(orig_trials, diss)
            text += (f"; under the original code's error model {pct(orig)} ({points(gap_o)}"
                     + (", within our 95 % interval" if inside_o else "") + ")")
            if not inside:
                (closer if abs(gap_o) < abs(gap) else wider).append((m, gap, gap_o))
            if not inside_o:
                remaining.append((m, gap_o))
        lines.append(text + ".")
    missed = []
    for (env, task, m), diss in DISSERTATION_STATED.items():
        r = next((r for r in rows if (r["env"], r["task"], r["method"]) == (env, task, m)), None)
        if r is None:
            continue
        orig = r.get("success_original_code")
        inside = bool(r.get("success")) and _within(r["success"], diss)
        if not inside:
            missed.append(r)
        lines.append(f"- {_pair(env, task)} ({m}): the text states {100 * diss:.0f} %; "
                     f"ours {pct(r['success_rate'])}"
                     + ("" if not orig else
                        f" ({pct(float(np.mean(orig)))} under the original code's error model)")
                     + (", the stated figure within our 95 % interval" if inside else "") + ".")
    toc = sorted((r for r in rows if r["method"] == "toc"), key=lambda r: r["success_rate"])
    low = [r for r in toc if r["success_rate"] < PAIR_TARGET]
    if low:
        lines.append(f"- TOC's pairs below {pct(PAIR_TARGET)} here, lowest first: {len(low)} of "
                     f"{len(toc)} (" + ", ".join(f"{_pair(r['env'], r['task'])} "
                                                 f"{pct(r['success_rate'])}" for r in low) + ").")
    elif toc:
        lines.append(f"- TOC reaches {pct(PAIR_TARGET)} or more on each of its {len(toc)} "
                     "pairs here.")
    why = []
    if closer:
        yaw = _base_yaw_sigma(rows)
        orig = ERROR_MODELS["original_code"]
        text = ("- The error model. The dissertation's text adds robot base error"
                + (f" (heading {math.degrees(yaw):g} deg: it moves a goal {HEADING_LEVER_M:g} m "
                   f"from the base by {100 * HEADING_LEVER_M * math.tan(yaw):.0f} cm)"
                   if yaw else "")
                + "; the original's Monte Carlo code drew it"
                + (" and then set it to 0" if not orig["base_error"] else "")
                + ". Under the original code's error model the gap to the dissertation "
                  "narrows for " + ", ".join(_change(*c) for c in closer))
        if wider:
            text += "; it widens for " + ", ".join(_change(*c) for c in wider)
        why.append(text + ".")
    if remaining:
        why.append("- The models. Our person is a capsule model built from anthropometric "
                   "tables, not the original's meshes; its cross-sections are calibrated so "
                   "that every goal lies at the original's distance from the skin "
                   "(docs/person_calibration.md), but the optimization models' safety margins "
                   "act on different shapes, and the bed, wall and wheelchair are boxes fitted "
                   "to the original's dimensions. Under the original code's error model, "
                   "outside our 95 % interval of the dissertation's figure: "
                   + ", ".join(f"{m} {points(g)}" for m, g in remaining) + ".")
    if missed:
        text = ("- The search. TOC's objective has many near-equal optima whose success under "
                "error differs widely; which one CMA-ES ends in depends on the seed, so a "
                "single run per task (the protocol) gives a noisy per-task figure (missed here: "
                + ", ".join(f"{_pair(r['env'], r['task'])} {pct(r['success_rate'])}"
                            for r in missed) + ")")
        spread = _toc_spread(runs)
        if spread is not None:
            (env, task), seeds, vals = spread
            text += (f". Across seeds {', '.join(map(str, seeds))} TOC's {_pair(env, task)} "
                     f"ranges {pct(min(vals))} to {pct(max(vals))}, the widest of its pairs")
        why.append(text + ".")
    if why:
        lines += ["", "Why we think they differ (see docs/chapter2_paper/README.md for the "
                      "measurements behind each point):", "", *why]
    return lines + [""]


def _base_yaw_sigma(rows: Sequence[Mapping[str, Any]]) -> float:
    """The largest robot-base heading sigma [rad] of the rooms in these rows."""
    from taskcentric.models.room import load_room

    return max((float(load_room(env).robot.error.get("theta", 0.0))
                for env in {r["env"] for r in rows}), default=0.0)


def _toc_spread(runs: Sequence[RunFigures]) -> Spread | None:
    """TOC's pair with the widest range of success over the runs found (two or more)."""
    have = sorted((r for r in runs if r.found and r.toc_pairs), key=lambda r: r.seed)
    if len(have) < 2:
        return None
    common = set.intersection(*(set(r.toc_pairs) for r in have))
    if not common:
        return None
    pair = max(sorted(common), key=lambda k: np.ptp([r.toc_pairs[k] for r in have]))
    return Spread(pair, [r.seed for r in have], [r.toc_pairs[pair] for r in have])


def _wall_section(w: Mapping[str, Any], nw: Mapping[str, Any]) -> list[str]:
    lines = ["## Shaving with and without the wall (Fig. 2.14)", "",
             "| room | configs | score | MC success | MC accuracy | seconds |",
             "|---|---|---|---|---|---|"]
    for name, r in (("bed (wall behind)", w), ("bed_no_wall", nw)):
        lines.append(f"| {name} | {r['n_configs']} | {r['score']:.4f} | "
                     f"{pct(r['success_rate'])} | {pct(r['accuracy_mean'])} | "
                     f"{r['seconds']:.1f} |")
    diff = nw["success_rate"] - w["success_rate"]
    lines += ["", f"Without the wall TOC's success is {pct(nw['success_rate'])} against "
                  f"{pct(w['success_rate'])} with it ({points(diff)})."]
    return lines + [""]
