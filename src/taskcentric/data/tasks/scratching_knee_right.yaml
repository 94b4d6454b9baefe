# Scratching Right Knee: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: scratching_knee_right
title: Scratching Right Knee
description: Scratching Right Knee
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: knee_right
  position: [0.02, 0.15, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_right
  position: [-0.02, 0.15, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_right
  position: [0, 0.15, 0.03]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_right
  position: [0, 0.15, -0.03]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
