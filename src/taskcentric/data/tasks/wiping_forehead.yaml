# Wiping Forehead: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: wiping_forehead
title: Wiping Forehead
description: One pose on the forehead, tilted 25 degrees.
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: head
  position: [0.15, 0, 0.08]
  quaternion_xyzw: [-0.2164, 0, 0.9763, 0]
  convention: original_journal
