# Bathing Lower Legs: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: bathing_legs
title: Bathing Lower Legs
description: 'Mannequin evaluation: knees, shins and feet.'
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: knee_left
  position: [0.12, 0, 0.1]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: knee_left
  position: [0.12, 0, -0.05]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: knee_left
  position: [0.12, 0, -0.21]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: knee_right
  position: [0.12, 0, 0.1]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: knee_right
  position: [0.12, 0, -0.05]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: knee_right
  position: [0.12, 0, -0.21]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: foot_left
  position: [0.12, 0, 0]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: foot_right
  position: [0.12, 0, 0]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
