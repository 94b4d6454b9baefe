"""Monte Carlo evaluation of chosen configurations under state-estimation error.

Error model (dissertation §2.4.2), all zero-mean Gaussian, one draw per trial:
the person's position (each uncontrollable parameter with its room ``sigma``:
x 2.5 cm, y 5 cm, and in the wheelchair yaw 5 deg) and, per configuration, the
robot base (room ``robot.error``: x, y 1 cm, yaw 5 deg). Each trial uses the
exact (test) geometry: a goal counts as reached when some configuration of the
set (and some free-parameter value) has a collision-free IK solution to it;
the trial succeeds when every goal is reached.

Two error models (``ERROR_MODELS``): ``dissertation``, the one above, as the
text states it; ``original_code``, what the original's Monte Carlo code ran
(original_system.md §7): no base error (drawn, then set to 0) and a wheelchair
yaw of 2.5 deg.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import InvalidInputError
from taskcentric.models.scene import Scene
from taskcentric.tasks.spec import TaskSpec
from taskcentric.toc.scoring import TocScorer

ERROR_MODELS: dict[str, dict] = {
    "dissertation": {"base_error": True, "person_sigma": {}},
    "original_code": {"base_error": False, "person_sigma": {"person/yaw": float(np.radians(2.5))}},
}


def error_sigmas(scene: Scene, *, base_error: bool = True,
                 person_sigma: Mapping[str, float] | None = None,
                 ) -> tuple[dict[str, float], NDArray[np.float64]]:
    """The error's standard deviations: per uncontrollable parameter (the room's
    ``sigma`` unless ``person_sigma`` overrides it) and of the robot base's (x, y,
    theta) (the room's ``robot.error``; zeros without ``base_error``). Takes an
    entry of :data:`ERROR_MODELS` as keywords."""
    person = {n: float((person_sigma or {}).get(n, p.sigma))
              for n, p in scene.parameters.items() if p.role == "uncontrollable"}
    err = scene.room.robot.error
    base = np.array([err.get("x", 0.0), err.get("y", 0.0), err.get("theta", 0.0)])
    return person, base if base_error else np.zeros(3)


@dataclass(frozen=True)
class MonteCarloResult:
    success_rate: float
    accuracy_mean: float
    accuracy_std: float
    trials: int
    success: NDArray[np.bool_]  # per trial
    accuracy: NDArray[np.float64]  # per trial

    def summary(self) -> dict[str, float | int]:
        return {
            "success_rate": self.success_rate,
            "accuracy_mean": self.accuracy_mean,
            "accuracy_std": self.accuracy_std,
            "trials": self.trials,
        }


def monte_carlo(
    scene: Scene,
    task: TaskSpec,
    configs: Sequence[Mapping[str, float]],
    *,
    trials: int = 200,
    seed: int = 0,
    nominal: Mapping[str, float] | None = None,
    base_error: bool = True,
    person_error: bool = True,
    person_sigma: Mapping[str, float] | None = None,
    progress: Callable[[int], None] | None = None,
) -> MonteCarloResult:
    """Success rate and accuracy of ``configs`` over ``trials`` sampled errors.

    ``scene`` should be the exact variant. ``nominal`` gives the estimated
    uncontrollable values (default: each parameter's nominal value);
    ``person_sigma`` overrides the room's sigma of some of them.
    """
    if trials < 1:
        raise InvalidInputError("--trials", trials, "a positive number of trials")
    if not configs:
        raise InvalidInputError("configs", configs, "at least one configuration")
    rng = np.random.default_rng(seed)
    unc = {n: p for n, p in scene.parameters.items() if p.role == "uncontrollable"}
    nominal = {n: float((nominal or {}).get(n, p.default)) for n, p in unc.items()}
    sig_person, sig_base = error_sigmas(scene, person_sigma=person_sigma)
    scorer = TocScorer(scene, task)
    n = task.n_goals
    success = np.zeros(trials, dtype=bool)
    accuracy = np.zeros(trials)
    for t in range(trials):
        h = dict(nominal)
        if person_error:
            for name in unc:
                h[name] = nominal[name] + rng.normal(0.0, sig_person[name])
        scorer.uncontrollable = h
        reached = np.zeros(n, dtype=bool)
        for c in configs:
            c = dict(c)
            if base_error:
                dx, dy, dth = rng.normal(0.0, 1.0, 3) * sig_base
                c["base_x"] += dx
                c["base_y"] += dy
                c["base_theta"] += dth
            if reached.all():
                continue
            reached |= scorer.score_config(c).reached
        accuracy[t] = reached.mean()
        success[t] = reached.all()
        if progress:
            progress(t + 1)
    return MonteCarloResult(
        float(success.mean()),
        float(accuracy.mean()),
        float(accuracy.std()),
        trials,
        success,
        accuracy,
    )
