# Wiping Mouth: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: wiping_mouth
title: Wiping Mouth
description: 'Wipe the mouth: three poses across the lips.'
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: head
  position: [0.15, 0, -0.065]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_journal
- frame: head
  position: [0.15, 0.03, -0.065]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_journal
- frame: head
  position: [0.15, -0.03, -0.065]
  quaternion_xyzw: [0, 0, 1, 0]
  convention: original_journal
