# The bed environment with the wall moved 2.99 m back (original shaving_no_wall,
# wall_x = -2.99) so the robot may also stand behind the headboard (x_min -1.5).
name: bed_no_wall
description: >-
  Autobed with the wall moved 2.99 m away from the headboard; the robot may work
  from the head end of the bed.
objects:
  - {type: bed, name: bed, pose: {x: 0.0, y: 0.0, yaw_deg: 0}}
  - {type: wall, name: wall, pose: {x: -3.08}}
person: {support: bed}
parameters:
  bed/height:    {role: controllable, bounds: [0.0, 0.25], default: 0.125}
  bed/head_rest: {role: controllable, bounds_deg: [0, 75], default_deg: 37.5}
  bed/leg_rest:  {role: fixed, value: 0}
  person/offset_x: {role: uncontrollable, sigma: 0.025, bounds: [-0.15, 0.15]}
  person/offset_y: {role: uncontrollable, sigma: 0.05, bounds: [-0.15, 0.15]}
  person/neck_rotation: {role: free, values_deg: [0]}
robot:
  bounds: {x: [-1.5, 3.0], y: [-1.7, 1.7], theta_deg: [-360, 360], torso: [0.0, 0.3]}
  initial: [{y: -0.85, theta_deg: 0}, {y: 0.85, theta_deg: 180}]
  error: {x: 0.01, y: 0.01, theta_deg: 5}
