# fullbody_participant6_capsule.skel (original_system.md §2.3). Dissertation §4.4.4:
# cerebral palsy, mainly the right side; dressed the right arm him/herself and was
# helped with the left (§9: left arm only).
name: participant6
description: cerebral palsy, right side impaired; the robot dresses the left arm only
source: original_system.md §2.3, §9; dissertation §4.4.4
arm:
  upper_arm_length: 0.250
  forearm_length: 0.250
  hand_length: 0.060
sleeves_needing_help: [left]
wheelchair: {}
