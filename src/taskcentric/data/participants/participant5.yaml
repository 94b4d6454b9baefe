# fullbody_participant5_capsule.skel (original_system.md §2.3). Dissertation §4.4.4:
# amputation of the right hand near the wrist, torn right rotator cuff; both arms
# dressed by the robot. The skel keeps a hand on both arms; so do we.
name: participant5
description: right-hand amputation near the wrist; both sleeves
source: original_system.md §2.3; dissertation §4.4.4
arm:
  upper_arm_length: 0.280
  forearm_length: 0.240
  hand_length: 0.050
sleeves_needing_help: [left, right]
wheelchair: {}
