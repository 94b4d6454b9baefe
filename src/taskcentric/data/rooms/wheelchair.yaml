# The TOC journal wheelchair environment: a wheelchair with an over-lap table,
# person seated facing +x (original_system.md §3, §4; error model of
# dissertation §2.4.2).
name: wheelchair
description: >-
  Wheelchair with an over-lap table (tray); the seated person may turn the head
  +-45 deg for face tasks.
objects:
  - {type: wheelchair, name: wheelchair, pose: {x: 0.0, y: 0.0, yaw_deg: 0}}
person: {support: wheelchair}
parameters:
  person/offset_x: {role: uncontrollable, sigma: 0.025, bounds: [-0.15, 0.15]}
  person/offset_y: {role: uncontrollable, sigma: 0.05, bounds: [-0.15, 0.15]}
  person/yaw:      {role: uncontrollable, sigma_deg: 5, bounds_deg: [-15, 15]}
  person/neck_rotation: {role: free, values_deg: [-45, 0, 45]}
robot:
  bounds: {x: [0.0, 2.5], y: [-1.7, 1.7], theta_deg: [-360, 360], torso: [0.0, 0.3]}
  initial: [{y: -0.85, theta_deg: 0}, {y: 0.85, theta_deg: 180}]   # one per side of the chair
  error: {x: 0.01, y: 0.01, theta_deg: 5}
