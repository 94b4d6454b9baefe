# fullbody_participant0_capsule.skel (original_system.md §2.3), the only model with
# range-of-motion rules coded in the original optimizer (§9). Radii from the skel;
# the fist sphere is the 50th-percentile model's (not listed for this skel).
name: participant0
description: the original's participant 0 model, with its coded range-of-motion rules
source: original_system.md §2.3 (lengths, radii) and §9 (range of motion)
arm:
  upper_arm_length: 0.300
  forearm_length: 0.280
  hand_length: 0.060
  upper_arm_radii: [0.05, 0.04]
  forearm_radii: [0.04, 0.03]
  fist_radius: 0.042
sleeves_needing_help: [left, right]
range_of_motion:
  left:
    joint_bounds_deg:
      elbow: [10, 135]
    rules:
      - quantity: upper_arm_elevation_deg
        max: 0
        note: upper arm not above horizontal
      - quantity: upper_arm_azimuth_deg
        min: 30
        max: 93
        note: upper arm between 30 and 93 deg from straight ahead (to the left)
  right:
    joint_bounds_deg:
      elbow: [30, 135]
    rules:
      - quantity: upper_arm_elevation_deg
        max: 0
        note: upper arm not above horizontal
      - quantity: upper_arm_azimuth_deg
        min: -93
        max: -10
        note: upper arm between 10 and 93 deg from straight ahead (to the right)
wheelchair: {}
