# Example of a personalised room, after the home evaluation (dissertation ch. 3):
# one accessible side of the bed (+y), a nightstand, an overbed table over the lap
# with a laptop whose screen faces the person. The overbed table limits the bed
# height; the head rest stays where the user can operate the laptop (40-55 deg).
name: bedroom_home
description: >-
  Bedroom with the Autobed against the wall, a nightstand on the right of the
  bed's head end, and an overbed table carrying a laptop. The robot works from
  the person's left (+y) side only.
objects:
  - {type: bed, name: bed}
  - {type: wall, name: wall, pose: {x: -0.09}}
  - {type: nightstand, name: nightstand, pose: {x: 0.30, y: -0.80}}
  - type: overbed_table
    name: overbed_table
    pose: {x: 1.05, y: 0.0}
    spec: {top_height: 0.95, column_y: -0.62}
  - type: laptop
    name: laptop
    placed_on: overbed_table
    pose: {x: 0.0, y: 0.0, yaw_deg: 180}   # screen toward the head end (-x)
person: {support: bed}
parameters:
  bed/height:    {role: controllable, bounds: [0.0, 0.08], default: 0.0}
  bed/head_rest: {role: controllable, bounds_deg: [40, 55], default_deg: 45}
  bed/leg_rest:  {role: fixed, value: 0}
  person/offset_x: {role: uncontrollable, sigma: 0.025, bounds: [-0.15, 0.15]}
  person/offset_y: {role: uncontrollable, sigma: 0.05, bounds: [-0.15, 0.15]}
  person/neck_rotation: {role: free, values_deg: [-60, -30, 0, 30, 60]}
robot:
  bounds: {x: [0.5, 2.5], y: [0.5, 2.0], theta_deg: [-225, -20], torso: [0.0, 0.3]}
  initial: [{y: 1.0, theta_deg: -90}]
  error: {x: 0.01, y: 0.01, theta_deg: 5}
