"""The layered graph of IK solutions along a trajectory (dissertation §4.3.8, Eq. 4.21-4.22).

Layer ``i`` holds the collision-free IK solutions of waypoint ``i`` (each a node
with a value, its JLWKI, Eq. 2.7). An edge joins a node of layer ``i`` to one of
layer ``i + 1`` when no joint of :data:`EDGE_JOINTS` (shoulder pan, shoulder lift,
upper-arm roll, elbow flex, wrist flex; the continuous rolls turn freely) moves
:data:`MAX_JOINT_STEP_DEG` or more. A path starts in layer 0.

* ``reach`` = N_p / N (Eq. 4.21), N_p the number of nodes of the longest path
  (1 when a path reaches the last layer; original_system.md §9's "furthest
  waypoint index / N" counting from 1);
* ``manipulability`` = the best path's summed node value / N (Eq. 4.22), the best
  path being the one of highest summed value among those reaching furthest.

The search is dynamic programming, one vectorised step per layer (the original's
A* maximisation gives the same best path: the graph is a DAG ordered by layer).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

EDGE_JOINTS = (0, 1, 2, 3, 5)
"""The joints whose change limits an edge (0-based PR2 arm joints)."""
MAX_JOINT_STEP_DEG = 40.0
CONTINUOUS_JOINTS = (4, 6)
"""The PR2's forearm and wrist rolls: unwrapped along the path."""


@dataclass(frozen=True)
class GraphResult:
    """The best path through the layers.

    Attributes:
        reach: N_p / N with N_p = furthest + 1 nodes on the path (1: complete).
        manipulability: the best path's summed value / N.
        furthest: the furthest layer a path from layer 0 reaches (-1: layer 0 empty).
        n_layers: N.
        path: the node index in each layer of the best path, layers 0..furthest.
        joint_path: ``(furthest + 1, n_joints)`` the path's joint values [rad], the
            continuous joints unwrapped along it.
        nodes_per_layer: ``(N,)``.
    """

    reach: float
    manipulability: float
    furthest: int
    n_layers: int
    path: tuple[int, ...]
    joint_path: FloatArray
    nodes_per_layer: NDArray[np.int64]

    @property
    def complete(self) -> bool:
        return self.n_layers > 0 and self.furthest == self.n_layers - 1


def best_path(layers: Sequence[FloatArray], values: Sequence[FloatArray], *,
              max_step_deg: float = MAX_JOINT_STEP_DEG,
              joints: Sequence[int] = EDGE_JOINTS) -> GraphResult:
    """The best path through ``layers`` (each ``(k_i, n_joints)`` joint values [rad],
    ``k_i`` may be 0) with node ``values`` (each ``(k_i,)``)."""
    n = len(layers)
    counts = np.array([len(v) for v in values], dtype=np.int64)
    if n == 0 or counts[0] == 0:
        return GraphResult(0.0, 0.0, -1, n, (), np.empty((0, 7)), counts)
    lim = math.radians(max_step_deg)
    J = list(joints)
    score = np.asarray(values[0], float).copy()
    back: list[NDArray[np.int64]] = []
    furthest = 0
    best_score = score
    for i in range(1, n):
        if counts[i] == 0:
            break
        prev = np.asarray(layers[i - 1], float)[:, J]
        cur = np.asarray(layers[i], float)[:, J]
        step = np.abs(cur[:, None, :] - prev[None, :, :]).max(axis=2)  # (k_i, k_{i-1})
        cand = np.where(step < lim, score[None, :], -np.inf)
        arg = cand.argmax(axis=1)
        top = cand[np.arange(len(arg)), arg]
        if not np.isfinite(top).any():
            break
        score = np.asarray(values[i], float) + top  # -inf where unreachable
        back.append(arg)
        furthest = i
        best_score = score
    end = int(np.argmax(best_score))
    total = float(best_score[end])
    path = [end]
    for arg in reversed(back):
        path.append(int(arg[path[-1]]))
    path.reverse()
    q = np.stack([np.asarray(layers[i], float)[k] for i, k in enumerate(path)])
    for j in CONTINUOUS_JOINTS:
        if j < q.shape[1]:
            q[:, j] = np.unwrap(q[:, j])
    reach = (furthest + 1) / n
    return GraphResult(reach, total / n, furthest, n, tuple(path), q, counts)
