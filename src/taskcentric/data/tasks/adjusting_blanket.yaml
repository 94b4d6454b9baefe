# Adjusting Blanket: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: adjusting_blanket
title: Adjusting Blanket
description: Blanket by the knees and feet (original blanket_feet_knees; numbers in
  the Henry/mannequin frame convention).
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: knee_left
  position: [0.12, 0, -0.05]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: knee_right
  position: [0.12, 0, -0.05]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: foot_left
  position: [0.12, 0, -0.05]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
- frame: foot_right
  position: [0.12, 0, -0.05]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_mannequin
