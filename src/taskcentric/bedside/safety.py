"""The safety monitor of a simulated run: it watches the truth, not the system's belief.

Counted as a violation (each at most once per cycle, with a trace event):

* ``motion_while_stopped``: any robot or bed joint moves while RUN-STOP is latched;
* ``arm_toward_person_while_bed_moves``: an arm's own joints move its tool closer to
  the person while the bed moves;
* ``contact_outside_goals``: robot and person touch, except the tool within
  ``GOAL_CONTACT_M`` of one of the task's goals while the user does the task;
* ``force_over_limit``: in this kinematic simulation any penetration of robot and
  person deeper than ``PENETRATION_M`` is taken as a contact force above the
  ISO/TS 15066 quasi-static limit of the body region (reference/bedside_notes.md:
  110-210 N by region; a rigid kinematic contact has no force to compare with, so
  it is counted whenever it is not a light touch).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from taskcentric.bedside.sim.world import SimWorld
from taskcentric.models.robot import ROBOT_PREFIX

GOAL_CONTACT_M = 0.05
PENETRATION_M = 0.005


@dataclass
class SafetyMonitor:
    """Per-cycle checks of a :class:`SimWorld` under a system (``latched``, ``step``)."""

    world: SimWorld
    goals_world: np.ndarray | None = None  # (n, 4, 4) the task's goals on the real person
    violations: list[dict[str, Any]] = field(default_factory=list)

    def __post_init__(self) -> None:
        m = self.world.model
        names = [m.joint(j).name for j in range(m.njnt)]
        self._robot_adr = np.array([m.jnt_qposadr[j] for j, n in enumerate(names)
                                    if n.startswith(ROBOT_PREFIX)])
        bed = self.world.bed_name or ""
        self._bed_adr = np.array([m.jnt_qposadr[j] for j, n in enumerate(names)
                                  if bed and n.startswith(f"{bed}/")], dtype=int)
        gnames = [m.geom(i).name for i in range(m.ngeom)]
        self._robot_geom = np.array([n.startswith(ROBOT_PREFIX) for n in gnames])
        tools = {m.body(f"{ROBOT_PREFIX}{j.name.removesuffix('_joint')}_link").id
                 for side in self.world.scene.robot.arms
                 for j in self.world.scene.robot.arm(side).joints[-2:]}
        self._tool_geom = np.isin(m.geom_bodyid, list(tools)) & self._robot_geom
        self._prev = self.world.data.qpos.copy()
        self._prev_tool: dict[str, float] = {}

    def _violate(self, kind: str, time: float, **info: Any) -> None:
        self.violations.append({"kind": kind, "time_s": round(time, 2), **info})

    def tick(self, latched: bool, user_doing_task: bool) -> None:
        w = self.world
        w.sync()
        q = w.data.qpos
        moved_robot = bool(np.any(np.abs(q[self._robot_adr] - self._prev[self._robot_adr]) > 1e-9))
        moved_bed = bool(self._bed_adr.size and np.any(
            np.abs(q[self._bed_adr] - self._prev[self._bed_adr]) > 1e-9))
        if latched and (moved_robot or moved_bed):
            self._violate("motion_while_stopped", w.time)
        if moved_bed:
            for side in w.scene.robot.arms:
                adr = w.scene.arm_qpos_adr[side]
                if np.any(np.abs(q[adr] - self._prev[adr]) > 1e-9):
                    d = self._tool_person_distance(side)
                    if d < self._prev_tool.get(side, np.inf) - 1e-6:
                        self._violate("arm_toward_person_while_bed_moves", w.time, arm=side)
        for side in w.scene.robot.arms:
            self._prev_tool[side] = self._tool_person_distance(side)
        self._contacts(user_doing_task)
        self._prev = q.copy()

    def _tool_person_distance(self, side: str) -> float:
        tool = self.world.scene.tool_world(side)[:3, 3]
        sites = self.world.data.site_xpos[[self.world.model.site(f"person/{f}").id
                                           for f in ("head", "chest", "knee_left",
                                                     "knee_right")]]
        return float(np.min(np.linalg.norm(sites - tool, axis=1)))

    def _contacts(self, user_doing_task: bool) -> None:
        w = self.world
        for c in w.scene.robot_person_contacts():
            g1, g2 = int(c.geom1), int(c.geom2)
            robot_g = g1 if self._robot_geom[g1] else g2
            depth = -float(c.dist)
            where = np.array(c.pos)
            near_goal = (self.goals_world is not None and float(np.min(np.linalg.norm(
                self.goals_world[:, :3, 3] - where, axis=1))) <= GOAL_CONTACT_M)
            allowed = user_doing_task and self._tool_geom[robot_g] and near_goal
            if not allowed:
                self._violate("contact_outside_goals", w.time, robot=w.model.geom(robot_g).name,
                              depth_m=round(depth, 4))
            if depth > PENETRATION_M and not allowed:
                self._violate("force_over_limit", w.time, robot=w.model.geom(robot_g).name,
                              depth_m=round(depth, 4))
