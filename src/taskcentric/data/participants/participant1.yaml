# fullbody_participant1_capsule.skel (original_system.md §2.3): lengths from the skel,
# radii the 50th-percentile model's. Dissertation §4.4.4: cerebral palsy, involuntary
# movements, full range of motion; the robot helped with both arms.
name: participant1
description: cerebral palsy with involuntary movements; full range of motion; both sleeves
source: original_system.md §2.3; dissertation §4.4.4
arm:
  upper_arm_length: 0.200
  forearm_length: 0.220
  hand_length: 0.050
sleeves_needing_help: [left, right]
wheelchair: {}
