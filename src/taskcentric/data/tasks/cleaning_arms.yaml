# Cleaning Arms: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: cleaning_arms
title: Cleaning Arms
description: Both upper arms and forearms (original arm_cuffs).
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: upper_arm_left
  position: [0.02, 0.11, -0.05]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: upper_arm_left
  position: [0.19, 0.11, -0.05]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: upper_arm_right
  position: [0.02, 0.11, 0.05]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: upper_arm_right
  position: [0.19, 0.11, 0.05]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: forearm_left
  position: [0.23, 0.11, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: forearm_right
  position: [0.23, 0.11, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
