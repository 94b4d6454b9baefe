"""Room and person file schemas: typos, units, ranges and names refused with the field path."""

from __future__ import annotations

import pytest

from taskcentric.errors import InvalidInputError, ModelFileError
from taskcentric.models.human import load_person
from taskcentric.models.room import list_rooms, load_room

ROOM = """name: custom
objects:
  - {type: bed, name: bed}
  - {type: wall, name: wall, pose: {x: -0.09}}
person: {support: bed}
parameters:
  bed/height: {role: controllable, bounds: [0.0, 0.25], default: 0.0}
  person/offset_x: {role: uncontrollable, sigma: 0.025}
robot:
  bounds: {x: [0.3, 3.0], y: [-1.7, 1.7], theta_deg: [-360, 360], torso: [0.0, 0.3]}
"""


def _room(tmp_path, old: str, new: str):
    assert old in ROOM
    p = tmp_path / "room.yaml"
    p.write_text(ROOM.replace(old, new, 1))
    return load_room(p)


@pytest.mark.parametrize(
    ("old", "new", "pattern"),
    [
        # an unknown person DoF used to be ignored
        ("person/offset_x:", "person/offset_z:",
         r"parameters\.person/offset_z = 'person/offset_z'.*did you mean 'person/offset_y'"),
        ("{type: bed, name: bed}", "{type: bed, name: bed, spec: {base_width: -1}}",
         r"objects\[0\]\.spec\.base_width = -1 .*> 0"),
        ("{type: bed, name: bed}", "{type: bed, name: bed, spec: {base_width: .inf}}",
         r"objects\[0\]\.spec\.base_width = inf .*finite"),
        ("{type: bed, name: bed}", "{type: bed, name: bed, spec: {base_x_min: 3}}",
         r"objects\[0\]\.spec\.base_x_min = 3\.0 .*base_x_min < base_x_max"),
        ("{type: bed, name: bed}", "{type: bed, name: bed, spec: {height_range: [0.3, 0.1]}}",
         r"objects\[0\]\.spec\.height_range = \[0\.3, 0\.1\] .*lo <= hi"),
        ("pose: {x: -0.09}", "pose: {x: -0.09, yaw: 1, yaw_deg: 50}",
         r"objects\[1\]\.pose .*only one of 'yaw' and 'yaw_deg'"),
        ("pose: {x: -0.09}", "pose: {x: 1e6}", r"objects\[1\]\.pose\.x = 1000000\.0 .*<= 20"),
        ("sigma: 0.025", "sigma: -0.1", r"person/offset_x\.sigma = -0\.1 .*>= 0"),
        ("sigma: 0.025", "sigma: '0.025'", r"person/offset_x\.sigma = '0\.025' .*a number"),
        ("{role: controllable,", "{role: Controllable,",
         r"parameters\.bed/height\.role = 'Controllable'.*did you mean 'controllable'"),
        ("{type: wall,", "{type: wal,", r"objects\[1\]\.type = 'wal'.*did you mean 'wall'"),
        ("name: custom", "name: ''", r"name = '' .*non-empty"),
        ("theta_deg: [-360, 360]", "theta_deg: [0, 9000]", r"theta_deg .*within \[-720, 720\]"),
        ("torso: [0.0, 0.3]", "torso: [0.0, 30]", r"robot\.bounds\.torso .*within \[0, 2\]"),
        ("robot:", "robots:", r"robots is not a field.*did you mean 'robot'"),
        ("person: {support: bed}", "person: {support: bed}\nperson: {support: bed}",
         r"duplicate key 'person'"),
    ],
)
def test_bad_room_fields(tmp_path, old, new, pattern):
    with pytest.raises((InvalidInputError, ModelFileError), match=pattern) as ei:
        _room(tmp_path, old, new)
    assert "room.yaml" in str(ei.value) and "\n" not in str(ei.value)


def test_every_builtin_room_validates():
    for name in list_rooms():
        assert load_room(name).objects


PERSON = "name: p\nsex: female\nstature_m: 1.6\nmass_kg: 60\n"


@pytest.mark.parametrize(
    ("extra", "pattern"),
    [
        ("segments: {upper_arm_lenght: 0.3}\n",
         r"segments\.upper_arm_lenght is not a field.*did you mean 'upper_arm_length'"),
        ("segments: {upper_arm_length: 0}\n", r"segments\.upper_arm_length = 0 .*> 0"),
        ("segments: {upper_arm_length: .nan}\n", r"segments\.upper_arm_length = nan .*finite"),
        ("range_of_motion_deg: {elbow_left: [90, 10]}\n",
         r"range_of_motion_deg\.elbow_left = \[90, 10\] .*lo <= hi"),
        ("range_of_motion_deg: {elbo_left: [0, 10]}\n",
         r"range_of_motion_deg\.elbo_left is not a field.*did you mean 'elbow_left'"),
        ("height: 1.7\n", r"height is not a field"),
    ],
)
def test_bad_person_fields(tmp_path, extra, pattern):
    p = tmp_path / "p.yaml"
    p.write_text(PERSON + extra)
    with pytest.raises(InvalidInputError, match=pattern):
        load_person(p)


@pytest.mark.parametrize(("old", "new", "pattern"), [
    ("sex: female", "sex: f", r"sex = 'f' .*one of: female, male"),
    ("stature_m: 1.6", "stature_m: 160", r"stature_m = 160 .*<= 2\.6"),
    ("mass_kg: 60", "mass_kg: true", r"mass_kg = True .*a number"),
    ("name: p\n", "", r"name = <missing>"),
])
def test_bad_person_values(tmp_path, old, new, pattern):
    p = tmp_path / "p.yaml"
    p.write_text(PERSON.replace(old, new))
    with pytest.raises(InvalidInputError, match=pattern):
        load_person(p)


def test_missing_person_file_is_named(tmp_path):
    with pytest.raises(ModelFileError, match="no such person file"):
        load_person(str(tmp_path / "nobody.yaml"))
