# PR2 description written for taskcentric from the public PR2 URDF facts
# (Willow Garage pr2_description, BSD): kinematic chain, hard and soft joint
# limits, and simplified collision geometry (boxes, capsules, spheres) that
# covers each link. Units: m, rad. Frames follow the URDF names.
#
# Schema (a user's robot file follows the same one):
#   base.footprint_to_base_link: base_link origin in base_footprint
#   base.collision: shapes in base_link
#   torso.joint: prismatic joint base_link -> torso_lift_link
#   arms.<left|right>.joints: chain from torso_lift_link; each joint has
#     origin [x, y, z] in the parent frame (all PR2 arm origins have rpy 0),
#     axis, hard [lower, upper] (null = continuous), soft [lower, upper]
#   arms.<arm>.tool_offset: tool frame in the last link (translation only)
#   collision shapes: {link, type: box|capsule|sphere, ...} in the link frame;
#     box: center, size (full extents); capsule: from, to, radius; sphere: center, radius
name: pr2
ik_backend: pr2_analytic
base:
  footprint_to_base_link: [0.0, 0.0, 0.051]
  collision:
    - {name: base, type: box, center: [0.0, 0.0, 0.115], size: [0.668, 0.668, 0.23]}
    - {name: spine, type: box, center: [-0.2945, 0.0, 0.443], size: [0.079, 0.42, 0.426]}
torso:
  joint:
    name: torso_lift_joint
    origin: [-0.05, 0.0, 0.739675]
    axis: [0.0, 0.0, 1.0]
    hard: [0.0, 0.33]
    soft: [0.0115, 0.325]
  collision:
    # lower torso (narrow column) and the upper block between the shoulders
    - {name: torso_lower, type: box, center: [-0.1145, 0.0, -0.2755], size: [0.195, 0.33, 0.461]}
    - {name: torso_upper, type: box, center: [-0.1680, 0.0, 0.1345], size: [0.240, 0.20, 0.359]}
head:
  joints:
    - {name: head_pan_joint, origin: [-0.01707, 0.0, 0.38145], axis: [0.0, 0.0, 1.0], hard: [-3.007, 3.007], soft: [-2.857, 2.857]}
    - {name: head_tilt_joint, origin: [0.068, 0.0, 0.0], axis: [0.0, 1.0, 0.0], hard: [-0.471238, 1.39626], soft: [-0.3712, 1.29626]}
  camera:
    # wide stereo camera in head_tilt_link, looking along +x
    position: [0.0682, 0.03, 0.1146]
    fovy_deg: 55.0
  collision:
    - {name: head_pan, link: head_pan_joint, type: box, center: [0.01585, 0.00075, 0.00675], size: [0.2577, 0.3213, 0.1452]}
    - {name: head_tilt, link: head_tilt_joint, type: box, center: [-0.0508, 0.0, 0.1006], size: [0.2636, 0.294, 0.109]}
arms:
  left:
    tool_offset: [0.18, 0.0, 0.0]
    joints:
      - {name: l_shoulder_pan_joint, origin: [0.0, 0.188, 0.0], axis: [0, 0, 1], hard: [-0.714601836603, 2.2853981634], soft: [-0.564601836603, 2.1353981634]}
      - {name: l_shoulder_lift_joint, origin: [0.1, 0.0, 0.0], axis: [0, 1, 0], hard: [-0.5236, 1.3963], soft: [-0.3536, 1.2963]}
      - {name: l_upper_arm_roll_joint, origin: [0.0, 0.0, 0.0], axis: [1, 0, 0], hard: [-0.8, 3.9], soft: [-0.65, 3.75]}
      - {name: l_elbow_flex_joint, origin: [0.4, 0.0, 0.0], axis: [0, 1, 0], hard: [-2.3213, 0.0], soft: [-2.1213, -0.15]}
      - {name: l_forearm_roll_joint, origin: [0.0, 0.0, 0.0], axis: [1, 0, 0], hard: null, soft: null}
      - {name: l_wrist_flex_joint, origin: [0.321, 0.0, 0.0], axis: [0, 1, 0], hard: [-2.18, 0.0], soft: [-2.0, -0.1]}
      - {name: l_wrist_roll_joint, origin: [0.0, 0.0, 0.0], axis: [1, 0, 0], hard: null, soft: null}
    # one entry per moving link, named by the joint that moves it
    collision:
      - {name: shoulder_pan, link: l_shoulder_pan_joint, type: capsule, from: [0.0, 0.0, -0.38], to: [0.0, 0.0, 0.03], radius: 0.115}
      - {name: shoulder_lift, link: l_shoulder_lift_joint, type: sphere, center: [0.0, 0.0, 0.0], radius: 0.125}
      - {name: upper_arm, link: l_upper_arm_roll_joint, type: capsule, from: [0.08, 0.0, 0.0], to: [0.39, 0.0, 0.0], radius: 0.095}
      - {name: forearm, link: l_forearm_roll_joint, type: capsule, from: [0.0, 0.0, 0.0], to: [0.29, 0.0, 0.0], radius: 0.075}
      # palm (mesh bounding box) and the closed fingers holding a tool, tips 2 cm past the tool frame
      - {name: palm, link: l_wrist_roll_joint, type: box, center: [0.0774, 0.0, 0.0], size: [0.096, 0.101, 0.0484]}
      - {name: fingers, link: l_wrist_roll_joint, type: box, center: [0.1625, 0.0, 0.0], size: [0.075, 0.06, 0.03]}
    # postures used to test whether the base pose alone collides (original_system.md §4)
    postures:
      up: [1.8, 2.45, 1.9, -2.0, -3.5, -1.5, 0.0]
      tucked: [1.5708, -0.52, 0.0, -2.0944, 0.0, 0.0, 0.0]
  right:
    tool_offset: [0.18, 0.0, 0.0]
    joints:
      - {name: r_shoulder_pan_joint, origin: [0.0, -0.188, 0.0], axis: [0, 0, 1], hard: [-2.2853981634, 0.714601836603], soft: [-2.1353981634, 0.564601836603]}
      - {name: r_shoulder_lift_joint, origin: [0.1, 0.0, 0.0], axis: [0, 1, 0], hard: [-0.5236, 1.3963], soft: [-0.3536, 1.2963]}
      - {name: r_upper_arm_roll_joint, origin: [0.0, 0.0, 0.0], axis: [1, 0, 0], hard: [-3.9, 0.8], soft: [-3.75, 0.65]}
      - {name: r_elbow_flex_joint, origin: [0.4, 0.0, 0.0], axis: [0, 1, 0], hard: [-2.3213, 0.0], soft: [-2.1213, -0.15]}
      - {name: r_forearm_roll_joint, origin: [0.0, 0.0, 0.0], axis: [1, 0, 0], hard: null, soft: null}
      - {name: r_wrist_flex_joint, origin: [0.321, 0.0, 0.0], axis: [0, 1, 0], hard: [-2.18, 0.0], soft: [-2.0, -0.1]}
      - {name: r_wrist_roll_joint, origin: [0.0, 0.0, 0.0], axis: [1, 0, 0], hard: null, soft: null}
    collision:
      - {name: shoulder_pan, link: r_shoulder_pan_joint, type: capsule, from: [0.0, 0.0, -0.38], to: [0.0, 0.0, 0.03], radius: 0.115}
      - {name: shoulder_lift, link: r_shoulder_lift_joint, type: sphere, center: [0.0, 0.0, 0.0], radius: 0.125}
      - {name: upper_arm, link: r_upper_arm_roll_joint, type: capsule, from: [0.08, 0.0, 0.0], to: [0.39, 0.0, 0.0], radius: 0.095}
      - {name: forearm, link: r_forearm_roll_joint, type: capsule, from: [0.0, 0.0, 0.0], to: [0.29, 0.0, 0.0], radius: 0.075}
      # palm (mesh bounding box) and the closed fingers holding a tool, tips 2 cm past the tool frame
      - {name: palm, link: r_wrist_roll_joint, type: box, center: [0.0774, 0.0, 0.0], size: [0.096, 0.101, 0.0484]}
      - {name: fingers, link: r_wrist_roll_joint, type: box, center: [0.1625, 0.0, 0.0], size: [0.075, 0.06, 0.03]}
    postures:
      up: [-1.8, 2.45, -1.9, -2.0, 3.5, -1.5, 0.0]
      tucked: [-1.5708, -0.52, 0.0, -2.0944, 0.0, 0.0, 0.0]
