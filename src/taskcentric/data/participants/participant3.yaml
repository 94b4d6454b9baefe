# fullbody_participant3_capsule.skel (original_system.md §2.3). Dissertation §4.4.4:
# partial paralysis of the right arm (C3-C8 spinal cord injury); dressed the right
# arm him/herself and was helped with the left (§9: left arm only).
name: participant3
description: right arm partly paralysed; the robot dresses the left arm only
source: original_system.md §2.3, §9; dissertation §4.4.4
arm:
  upper_arm_length: 0.280
  forearm_length: 0.270
  hand_length: 0.050
sleeves_needing_help: [left]
wheelchair: {}
