"""The methods compared in the Chapter 2 study: TOC and the three baselines.

All share TOC's scene, bounds, initializations, seeds and search budget
(dissertation 2.4.2, original_system.md §6); they differ in the objective and
in how many configurations they may choose:

* ``toc``: Eq. 2.10, one or two configurations.
* ``ik``: the IK-solver baseline: TC-reachability only (a goal counts when a
  collision-free IK solution reaches it), one configuration, the search stops at
  the first configuration that reaches every goal.
* ``capability_map``: maximize the mean capability (offline reachability
  database, orientation ignored, no collisions) of the goal positions; one
  configuration.
* ``capability_map_collision``: the same, a goal's capability counting only if a
  collision-free IK solution reaches it.
* ``toc_robust`` (beyond the dissertation, the package's default): TOC's search,
  its candidates screened, refined and selected for success under the error
  model on the exact models (:mod:`taskcentric.toc.robust`), one or two
  configurations.
"""

from __future__ import annotations

from typing import Any

from taskcentric.errors import InvalidInputError

METHODS = ("toc", "ik", "capability_map", "capability_map_collision", "toc_robust")


def select(
    method: str,
    task: str,
    env: str,
    *,
    person: str = "male_50th",
    budget: str = "paper",
    seed: int = 0,
    capability_map=None,
    max_configs: int = 2,
    **kw: Any,
) -> dict[str, Any]:
    """Configurations chosen by ``method``: a result dict like ``toc optimize``'s."""
    from taskcentric.toc.api import optimize

    if method not in METHODS:
        raise InvalidInputError("method", method, choices=METHODS)
    if method in ("toc", "toc_robust"):
        out = optimize(task, env, person=person, budget=budget, seed=seed,
                       max_configs=max_configs, method=method, **kw)
    elif method == "ik":
        out = optimize(task, env, person=person, budget=budget, seed=seed, max_configs=1,
                       objective="reach", target=1.0, method="toc", **kw)
    else:
        if capability_map is None:
            raise InvalidInputError("capability_map", None, f"a capability map for {method}")
        out = optimize(task, env, person=person, budget=budget, seed=seed, max_configs=1,
                       objective=method, capability_map=capability_map, method="toc", **kw)
    out["method"] = method
    return out
