# Shaving: goal poses of the gripper tool frame relative to body frames.
# 'convention' names the frame convention the numbers are written in; see taskcentric.tasks.spec.
name: shaving
title: Shaving
description: Eight poses recorded from a person shaving (chin and both cheeks).
arm: left
source: original_system.md §1.2-§1.4 (hrl-assistive data_reader_task.py)
goals:
- frame: head
  position: [0.1536, 0.0009, -0.1116]
  quaternion_xyzw: [-0.0303, -0.0002, -0.9995, 0.0069]
  convention: original_journal
- frame: head
  position: [0.1599, 0.0022, -0.0113]
  quaternion_xyzw: [0.0813, 0.0006, -0.9967, 0.0069]
  convention: original_journal
- frame: head
  position: [0.1268, 0.1056, -0.0607]
  quaternion_xyzw: [-0.119, -0.0391, -0.9449, 0.3025]
  convention: original_journal
- frame: head
  position: [0.0637, 0.162, -0.0211]
  quaternion_xyzw: [-0.0173, 0.0662, -0.8349, 0.5461]
  convention: original_journal
- frame: head
  position: [0.0558, 0.1661, -0.0895]
  quaternion_xyzw: [-0.1451, -0.0183, -0.8224, 0.5498]
  convention: original_journal
- frame: head
  position: [0.1362, -0.0858, -0.0793]
  quaternion_xyzw: [0.1298, 0.022, 0.954, 0.2692]
  convention: original_journal
- frame: head
  position: [0.0558, -0.1706, -0.0602]
  quaternion_xyzw: [0.1184, -0.036, 0.8355, 0.5354]
  convention: original_journal
- frame: head
  position: [0.0598, -0.1701, -0.0032]
  quaternion_xyzw: [-0.0016, 0.0393, 0.8198, 0.5713]
  convention: original_journal
