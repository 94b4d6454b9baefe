# The TOC journal bed environment: the simulated Autobed against a wall
# (original_system.md §3, bounds and initializations §4).
name: bed
description: >-
  Autobed (robotic bed) with the wall just behind the headboard; person supine on
  the bed. Bed height and head-rest angle are controllable (allow_additional_movement = 1).
objects:
  - {type: bed, name: bed, pose: {x: 0.0, y: 0.0, yaw_deg: 0}, spec: {}}
  - {type: wall, name: wall, pose: {x: -0.09}}
person: {support: bed}
parameters:
  bed/height:    {role: controllable, bounds: [0.0, 0.25], default: 0.125}
  bed/head_rest: {role: controllable, bounds_deg: [0, 75], default_deg: 37.5}
  bed/leg_rest:  {role: fixed, value: 0}
  person/offset_x: {role: uncontrollable, sigma: 0.025, bounds: [-0.15, 0.15]}
  person/offset_y: {role: uncontrollable, sigma: 0.05, bounds: [-0.15, 0.15]}
  person/neck_rotation: {role: free, values_deg: [0]}
robot:
  bounds: {x: [0.3, 3.0], y: [-1.7, 1.7], theta_deg: [-360, 360], torso: [0.0, 0.3]}
  initial: [{y: -0.85, theta_deg: 0}, {y: 0.85, theta_deg: 180}]   # one per side of the bed
  error: {x: 0.01, y: 0.01, theta_deg: 5}   # dissertation §2.4.2
