# Feeding: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: feeding
title: Feeding
description: Spoon approach line out of the mouth.
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: head
  position: [0.13, 0, -0.065]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_journal
- frame: head
  position: [0.23, 0, -0.065]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_journal
- frame: head
  position: [0.33, 0, -0.065]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_journal
constraints:
  bed/head_rest:
    bounds_deg: [55, 75]
