# Scratching Right Upper Arm: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: scratching_upper_arm_right
title: Scratching Right Upper Arm
description: Scratching Right Upper Arm
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: upper_arm_right
  position: [0.02, 0.11, 0.05]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: upper_arm_right
  position: [0.14, 0.11, 0.05]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
