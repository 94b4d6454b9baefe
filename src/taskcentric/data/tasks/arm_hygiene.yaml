# Arm Hygiene: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: arm_hygiene
title: Arm Hygiene
description: 'Mannequin evaluation: upper arms and forearms.'
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: upper_arm_left
  position: [0.08, 0, -0.05]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: upper_arm_left
  position: [0.08, 0, -0.19]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: upper_arm_right
  position: [0.08, 0, -0.05]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: upper_arm_right
  position: [0.08, 0, -0.19]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: forearm_left
  position: [0.11, 0, -0.23]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: forearm_right
  position: [0.11, 0, -0.23]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
