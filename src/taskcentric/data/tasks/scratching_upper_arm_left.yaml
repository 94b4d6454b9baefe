# Scratching Left Upper Arm: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: scratching_upper_arm_left
title: Scratching Left Upper Arm
description: Scratching Left Upper Arm
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: upper_arm_left
  position: [0.02, 0.11, -0.05]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: upper_arm_left
  position: [0.14, 0.11, -0.05]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
