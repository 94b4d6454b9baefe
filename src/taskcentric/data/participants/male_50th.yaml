# The generic person of TOORAD's feasibility space (dissertation §4.3.4: "a generic
# human model based on a 50 percentile male"): the DART capsule model
# fullbody_50percentile_capsule.skel (original_system.md §2.3).
name: male_50th
description: 50th-percentile male capsule model; the feasibility space is computed on it
source: original_system.md §2.3 (fullbody_50percentile_capsule.skel)
arm:
  upper_arm_length: 0.279
  forearm_length: 0.257
  hand_length: 0.074
  upper_arm_radii: [0.053, 0.033]
  forearm_radii: [0.033, 0.0215]
  fist_radius: 0.042
body:
  shoulder_half_width: 0.179
  shoulder_height: 0.55
sleeves_needing_help: [left, right]
wheelchair: {}
