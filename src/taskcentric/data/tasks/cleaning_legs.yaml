# Cleaning Legs: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: cleaning_legs
title: Cleaning Legs
description: Thighs, knees and shins (original bathe_legs).
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: thigh_left
  position: [0.24, 0.2, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: thigh_right
  position: [0.24, 0.2, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_left
  position: [-0.03, 0.15, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_left
  position: [-0.17, 0.11, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_left
  position: [-0.34, 0.11, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_right
  position: [-0.03, 0.15, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_right
  position: [-0.17, 0.11, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
- frame: knee_right
  position: [-0.34, 0.11, 0]
  quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]
  convention: original_journal
