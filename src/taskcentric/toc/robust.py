"""The robust TOC objective: TOC's score in expectation over the error model.

TOC (dissertation 2.3) scores a configuration set for the person where they are
estimated to be and relies on the safety margin and on TC-manipulability to make
the choice robust to estimation error; the dissertation names an explicit
robustness term as future work (2.5.2, 5.2.1). ``toc_robust`` scores a set by its
*expected* TOC score under the same error model the Monte Carlo evaluation
draws from (the room's person ``sigma``s and the robot's base ``error``), by a
sample average over ``K`` fixed draws (common random numbers for the whole
search, so CMA-ES sees one deterministic objective)::

    S_robust(R) = max_{subset} 1/K sum_d max(S(R_subset + e_d, h + u_d), 0)

with draw 0 the error-free case, ``u_d`` a person offset and ``e_d`` one base
error per configuration of the set; a draw where nothing is reached counts 0
(when no draw reaches anything, the mean of TOC's negative heuristics guides the
search instead). The best subset is chosen on the average,
so a second configuration is kept only when it helps in expectation. The draws
come from the search seed, never from the evaluation's trial seed.

A handful of draws can be overfitted: CMA-ES finds sets that pass exactly those
draws (measured with a first version, before the held-out step and two fixes to
the draws: feeding in the bed, one goal, 8 draws: expected score 0.989, Monte
Carlo success 63.5 % against plain TOC's 90 %). So the method ends with
model selection on held-out draws: :func:`select_by_validation` scores every
candidate set (each CMA-ES run's set of the robust search and of a plain TOC
search with the same seed) on ``VALIDATION_SAMPLES`` fresh draws of another
stream and keeps the best.

The scene is TOC's optimization scene, its margins included, although the base
margin stands in for the base error drawn here: measured on feeding in the bed
(quick budget, 200 trials), without the base margin 91.5 % success, with it 90 %.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from taskcentric.errors import InvalidInputError
from taskcentric.toc.scoring import SetScore, TocScorer, combine, subset_terms

BASE_KEYS = {"base_x": "x", "base_y": "y", "base_theta": "theta"}
VALIDATION_SAMPLES = 64  # held-out draws that choose among the candidate sets
SEARCH_STREAM, VALIDATION_STREAM = 0x70B57, 0x7A11D


class RobustTocScorer(TocScorer):
    """A :class:`TocScorer` whose set scores average over ``samples`` error draws.

    Args:
        samples: draws of the error model, the error-free one included (>= 2).
        seed: seed of the draws; ``stream`` tells the search's draws from held-out ones.
        max_configs: the largest set that will be scored (one base error per slot).
        Others as :class:`TocScorer`.
    """

    def __init__(self, scene, task, *, samples: int = 8, seed: int = 0, max_configs: int = 2,
                 stream: int = SEARCH_STREAM, **kw) -> None:
        super().__init__(scene, task, **kw)
        if not isinstance(samples, int) or samples < 2:
            raise InvalidInputError("robust samples", samples,
                                    "an integer >= 2 (the error-free case and one draw or more)")
        rng = np.random.default_rng([int(seed), int(stream)])
        unc = {n: p for n, p in scene.parameters.items()
               if p.role == "uncontrollable" and p.sigma > 0}
        err = scene.room.robot.error
        self.samples = samples
        self.person_draws: list[dict[str, float]] = [{}]
        self.base_draws: list[list[dict[str, float]]] = [[{} for _ in range(max_configs)]]
        for _ in range(samples - 1):
            self.person_draws.append({n: float(rng.normal(0.0, p.sigma)) for n, p in unc.items()})
            self.base_draws.append([
                {k: float(rng.normal(0.0, err.get(e, 0.0))) for k, e in BASE_KEYS.items()}
                for _ in range(max_configs)
            ])

    def _perturbed(self, config: Mapping[str, float], d: int, slot: int) -> dict[str, float]:
        c = dict(config)
        where = {**self._nominal, **self.uncontrollable}
        for name, du in self.person_draws[d].items():
            c[name] = where[name] + du
        for k, de in self.base_draws[d][slot].items():
            c[k] += de
        return c

    def check_sets(self, sets: Sequence[Sequence[Mapping[str, float]]]) -> None:
        """As TocScorer's, and no set larger than the draws have base errors for."""
        super().check_sets(sets)
        for c in sets:
            if len(c) > len(self.base_draws[0]):
                raise InvalidInputError("configs", len(c),
                                        f"at most {len(self.base_draws[0])} configurations")

    def score_sets(self, sets: Sequence[Sequence[Mapping[str, float]]]) -> list[SetScore]:
        self.check_sets(sets)
        flat = [self._perturbed(c, d, j) for cs in sets for d in range(self.samples)
                for j, c in enumerate(cs)]
        scores = self.score_configs(flat)
        out, i = [], 0
        for cs in sets:
            n = len(cs)
            draws = []
            for _ in range(self.samples):
                draws.append(combine(scores[i:i + n], self.weights, self.beta))
                i += n
            mean = {sub: _expected([dr.subset_scores[sub] for dr in draws])
                    for sub in draws[0].subset_scores}
            best = max(mean, key=lambda s: (mean[s], -len(s)))
            pr, pm = np.mean([subset_terms(dr.per_config, best, self.weights) for dr in draws],
                             axis=0)
            out.append(SetScore(mean[best], float(pr), float(pm), best, mean,
                                draws[0].per_config))
        return out


def _expected(scores: Sequence[float]) -> float:
    """The mean over draws, a draw where nothing is reached counting 0; when nothing
    is reached in any draw, the mean of the (negative) heuristics that guide the
    search toward the goals."""
    s = np.asarray(scores, dtype=float)
    return float(np.maximum(s, 0.0).mean()) if (s > 0).any() else float(s.mean())


def select_by_validation(
    scene,
    task,
    candidates: Sequence[tuple[str, Sequence[Mapping[str, float]]]],
    *,
    seed: int,
    max_configs: int = 2,
    samples: int = VALIDATION_SAMPLES,
    **kw,
) -> tuple[int, SetScore, dict[str, float]]:
    """The candidate set with the best expected score on ``samples`` held-out draws
    (plus the error-free case): (its index, its score, every candidate's score).
    Ties go to the earlier candidate."""
    if not candidates:
        raise InvalidInputError("candidates", candidates, "at least one candidate set")
    val = RobustTocScorer(scene, task, samples=samples + 1, seed=seed, max_configs=max_configs,
                          stream=VALIDATION_STREAM, **kw)
    scores = val.score_sets([c for _, c in candidates])
    best = max(range(len(scores)), key=lambda i: (scores[i].score, -i))
    return best, scores[best], {label: s.score for (label, _), s in zip(candidates, scores)}
