# The bed environment with an ordinary (non-robotic) bed: flat at its lowest
# height, as the original journal's allow_additional_movement = 0 runs.
name: bed_fixed
description: >-
  The same bed and wall, but the bed does not move: flat, lowest height. For the
  design comparison robotic vs fixed bed (dissertation 2.5.1).
objects:
  - {type: bed, name: bed, pose: {x: 0.0, y: 0.0, yaw_deg: 0}}
  - {type: wall, name: wall, pose: {x: -0.09}}
person: {support: bed}
parameters:
  bed/height:    {role: fixed, value: 0.0}
  bed/head_rest: {role: fixed, value: 0.0}
  bed/leg_rest:  {role: fixed, value: 0}
  person/offset_x: {role: uncontrollable, sigma: 0.025, bounds: [-0.15, 0.15]}
  person/offset_y: {role: uncontrollable, sigma: 0.05, bounds: [-0.15, 0.15]}
  person/neck_rotation: {role: free, values_deg: [0]}
robot:
  bounds: {x: [0.3, 3.0], y: [-1.7, 1.7], theta_deg: [-360, 360], torso: [0.0, 0.3]}
  initial: [{y: -0.85, theta_deg: 0}, {y: 0.85, theta_deg: 180}]
  error: {x: 0.01, y: 0.01, theta_deg: 5}
