"""The person: body dimensions, person files, a capsule MuJoCo model and postures.

One module per part; every public name is re-exported here:

* :mod:`.dimensions`: :class:`BodyDimensions`, the 50th-percentile reference
  bodies, :func:`scaled_body`, :func:`body_with_overrides`;
* :mod:`.joints`: joint names and default ranges of motion;
* :mod:`.person_file`: :class:`PersonProfile`, :func:`load_person`,
  :func:`builtin_people` (the person YAML format);
* :mod:`.body`: the MuJoCo capsule tree (:func:`add_person`), its frames
  (:data:`FRAMES`, :func:`frame_world_poses`) and forward kinematics;
* :mod:`.posture`: supine on a bed, seated in a wheelchair.

The person is a tree of capsules (feet are boxes) built into a caller's
``mujoco.MjSpec`` by :func:`add_person`. At ``qpos = 0`` the body stands in the
anatomical reference posture in its own frame: ``x`` forward (anterior), ``y``
to the person's left, ``z`` up; the root body (the pelvis) has its origin at
the midpoint between the hip joint centres. Six root joints (three slides along
world axes, then yaw about ``z``, pitch about ``y``, roll about ``x``) place the
body; the posture functions (:func:`posture_supine_on_bed`,
:func:`posture_seated_in_wheelchair`) return joint values that make it lie on a
bed or sit in a wheelchair, following the furniture's current geometry.

Named frames (MuJoCo sites, listed in :data:`FRAMES`) follow the axis
conventions of the original OpenRAVE human model (Kapusta 2018 code,
``autobed_simulation_normal.URDF``), so task goal poses written in those
frames copy over unchanged:

* head-like frames (head, mouth, forehead, eyes, chest, feet) have, in the
  standing reference posture, ``x`` forward, ``y`` left, ``z`` up; lying
  supine on a flat bed that is ``x`` = world ``+z`` (out of the face),
  ``y`` = world ``+y``, ``z`` = world ``-x`` (toward the head end);
* limb frames (upper arm, forearm, hand, thigh, shin) have ``x`` along the
  segment toward its distal end, ``y`` anterior and ``z = x cross y``; the
  right-side frames are *not* mirrored;
* knee frames have ``x`` from the knee toward the hip, ``y`` anterior and
  ``z = x cross y`` (world ``+y`` when supine).

Dimensions default to a 50th-percentile adult (ANSUR II medians, Assistive Gym
and the original models as cross-checks; see the field notes of
:class:`BodyDimensions`). Units are SI: metres, kilograms, radians (names
ending in ``_deg`` are degrees).
"""

from taskcentric.models.human.body import (
    EXACT_SUFFIX,
    FRAMES,
    HEAD_SINK,
    INFLATE_FOOT,
    INFLATE_RADIUS,
    SKIN_RGBA,
    SiteHeights,
    add_person,
    apply_posture,
    frame_world_poses,
    site_heights,
    trunk_layout,
)
from taskcentric.models.human.dimensions import (
    GIRTH_FIELDS,
    LENGTH_FIELDS,
    SEGMENT_FIELDS,
    SEXES,
    BodyDimensions,
    Sex,
    body_with_overrides,
    default_body,
    scaled_body,
)
from taskcentric.models.human.joints import (
    BODY_JOINTS,
    DEFAULT_RANGE_OF_MOTION_DEG,
    JOINT_NAMES,
    ROOT_JOINTS,
    SIDES,
)
from taskcentric.models.human.person_file import (
    PersonProfile,
    builtin_people,
    default_profile,
    load_person,
)
from taskcentric.models.human.posture import (
    SEATED_HEAD_TILT,
    SUPINE_ARM_SINK,
    SUPINE_ELBOW_ABDUCTION,
    posture_seated_in_wheelchair,
    posture_supine_on_bed,
)

__all__ = [
    "BODY_JOINTS",
    "DEFAULT_RANGE_OF_MOTION_DEG",
    "EXACT_SUFFIX",
    "FRAMES",
    "GIRTH_FIELDS",
    "HEAD_SINK",
    "INFLATE_FOOT",
    "INFLATE_RADIUS",
    "JOINT_NAMES",
    "LENGTH_FIELDS",
    "ROOT_JOINTS",
    "SEATED_HEAD_TILT",
    "SEGMENT_FIELDS",
    "SEXES",
    "SIDES",
    "SKIN_RGBA",
    "SUPINE_ARM_SINK",
    "SUPINE_ELBOW_ABDUCTION",
    "BodyDimensions",
    "PersonProfile",
    "Sex",
    "SiteHeights",
    "add_person",
    "apply_posture",
    "body_with_overrides",
    "builtin_people",
    "default_body",
    "default_profile",
    "frame_world_poses",
    "load_person",
    "posture_seated_in_wheelchair",
    "posture_supine_on_bed",
    "scaled_body",
    "site_heights",
    "trunk_layout",
]
