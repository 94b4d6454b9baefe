"""Robot-assisted dressing (TOORAD, dissertation Chapter 4).

One module per part:

* :mod:`.arm`: the 4-DoF arm of the original (shoulder x, y, z, elbow), its
  kinematics and tapered capsules;
* :mod:`.rom`: range of motion (angle bounds, pose rules);
* :mod:`.participant`: participants and their files (built-ins in
  ``taskcentric/data/participants``);
* :mod:`.garment`: the hospital gown (sleeve tube, shoulder stretch limits);
* :mod:`.policy`: the sleeve-pulling trajectory policy;
* :mod:`.cloth`: the MuJoCo flex simulation of one pull;
* :mod:`.outcome`: success / caught / missed from the cloth's geometry and forces;
* :mod:`.fig44`: Fig. 4.4 (outcomes over forearm angle x tool offset);
* :mod:`.cli`: the ``taskcentric dressing`` commands.
"""

from taskcentric.dressing.arm import DOF_BOUNDS_DEG, DOF_NAMES, ArmDimensions, ArmGeometry, pose_arm
from taskcentric.dressing.cloth import ClothParams, PullResult, build_scene, simulate_pull
from taskcentric.dressing.garment import GownSpec, sleeve_mesh
from taskcentric.dressing.participant import Participant, builtin_participants, load_participant
from taskcentric.dressing.policy import SUBTASKS, sleeve_trajectory
from taskcentric.dressing.rom import ArmRangeOfMotion, PoseRule, rom_penalty, violations

__all__ = [
    "DOF_BOUNDS_DEG",
    "DOF_NAMES",
    "SUBTASKS",
    "ArmDimensions",
    "ArmGeometry",
    "ArmRangeOfMotion",
    "ClothParams",
    "GownSpec",
    "Participant",
    "PoseRule",
    "PullResult",
    "build_scene",
    "builtin_participants",
    "load_participant",
    "pose_arm",
    "rom_penalty",
    "simulate_pull",
    "sleeve_mesh",
    "sleeve_trajectory",
    "violations",
]
