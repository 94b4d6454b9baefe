"""Participant files: the built-ins load; bad files are refused naming file, field, value."""

from __future__ import annotations

import pytest

from taskcentric.dressing.participant import builtin_participants, load_participant
from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError

GOOD = """name: tester
arm:
  upper_arm_length: 0.30
  forearm_length: 0.28
  hand_length: 0.06
  upper_arm_radii: [0.05, 0.04]
  forearm_radii: [0.04, 0.03]
sleeves_needing_help: [left]
range_of_motion:
  left:
    joint_bounds_deg: {elbow: [10, 135]}
    rules:
      - {quantity: upper_arm_elevation_deg, max: 0}
wheelchair: {}
"""


def _load(tmp_path, old: str = "", new: str = ""):
    assert old in GOOD
    p = tmp_path / "p.yaml"
    p.write_text(GOOD.replace(old, new, 1))
    return load_participant(p), str(p)


def test_at_least_four_builtins_load_with_the_dimensions_of_section_2_3():
    names = builtin_participants()
    assert {"participant0", "participant1", "participant3", "participant5",
            "participant6"} <= set(names)
    lengths = {n: (load_participant(n).arms["left"].upper_arm_length,
                   load_participant(n).arms["left"].forearm_length) for n in names}
    assert lengths["participant0"] == (0.300, 0.280)
    assert lengths["participant1"] == (0.200, 0.220)
    assert lengths["participant5"] == (0.280, 0.240)
    # participants 3 and 6 were helped with the left arm only (original_system.md §9)
    assert load_participant("participant3").sleeves == ("left",)
    assert load_participant("participant6").sleeves == ("left",)
    assert load_participant("participant1").sleeves == ("left", "right")
    p0 = load_participant("participant0")
    assert p0.arms["right"].forearm_radii == (0.04, 0.03)
    assert p0.rom["right"].bounds_deg["elbow"] == (30.0, 135.0)
    assert len(p0.rom["left"].rules) == 2


def test_a_good_file_loads(tmp_path):
    p, _ = _load(tmp_path)
    assert p.name == "tester" and p.sleeves == ("left",)
    assert p.arms["left"].fist_radius == 0.042  # the 50th-percentile default
    assert p.rom["left"].bounds_deg["elbow"] == (10.0, 135.0)
    assert p.rom["right"].rules == ()
    assert p.wheelchair is not None and p.wheelchair.seat_height == 0.45


@pytest.mark.parametrize(
    ("old", "new", "pattern"),
    [
        ("  forearm_length: 0.28", "  forearm_lenght: 0.28",
         r"p\.yaml: arm\.forearm_lenght is not a field here; .*did you mean 'forearm_length'"),
        ("  forearm_length: 0.28", "  forearm_length: -0.28",
         r"arm\.forearm_length = -0\.28 is not valid; expected a number > 0\.02"),
        ("  forearm_length: 0.28", "  forearm_length: '0.28'",
         r"arm\.forearm_length = '0\.28' is not valid; expected a number"),
        ("upper_arm_radii: [0.05, 0.04]", "upper_arm_radii: [0.05]",
         r"arm\.upper_arm_radii = \[0\.05\] is not valid"),
        ("sleeves_needing_help: [left]", "sleeves_needing_help: [left, left]",
         r"sleeves_needing_help = \['left', 'left'\] .*each of left, right at most once"),
        ("sleeves_needing_help: [left]", "sleeves_needing_help: [leftt]",
         r"sleeves_needing_help\[0\] = 'leftt' .*did you mean 'left'"),
        ("{quantity: upper_arm_elevation_deg, max: 0}",
         "{quantity: upper_arm_elevation_deg, min: 10, max: 0}",
         r"range_of_motion\.left\.rules\[0\] .*min <= max"),
        ("{quantity: upper_arm_elevation_deg, max: 0}", "{quantity: upper_arm_height, max: 0}",
         r"rules\[0\]\.quantity = 'upper_arm_height' .*upper_arm_elevation_deg"),
        ("elbow: [10, 135]", "elbow: [135, 10]", r"joint_bounds_deg\.elbow .*lo <= hi"),
        ("elbow: [10, 135]", "elbow: [140, 170]",
         r"joint_bounds_deg\.elbow = \[140\.0, 170\.0\] .*overlapping the optimizer's \[0, 135\]"),
        ("wheelchair: {}", "wheelchair: {seat_height: 4}",
         r"wheelchair\.seat_height = 4 .*<= 1"),
        ("name: tester", "name: tester\ncolour: blue", r"colour is not a field here"),
    ],
)
def test_bad_fields_are_refused_with_file_path_value_and_what_is_valid(tmp_path, old, new,
                                                                       pattern):
    with pytest.raises(InvalidInputError, match=pattern):
        _load(tmp_path, old, new)


def test_impossible_dimensions_are_refused(tmp_path):
    # a forearm thicker than it is long
    with pytest.raises(InvalidInputError, match=r"p\.yaml: arm\.forearm_radii = \[0\.04, 0\.03\] "
                       r"is not valid; expected radii smaller than forearm_length = 0\.035 m"):
        _load(tmp_path, "  forearm_length: 0.28", "  forearm_length: 0.035")
    with pytest.raises(InvalidInputError, match=r"arm\.upper_arm_length = 2\.5 .*<= 0\.8"):
        _load(tmp_path, "  upper_arm_length: 0.30", "  upper_arm_length: 2.5")


def test_unknown_participant_lists_the_builtins(tmp_path):
    with pytest.raises(UnknownNameError, match=r"participant = 'participant9'.*participant0"):
        load_participant("participant9")
    with pytest.raises(ModelFileError, match="no such participant file"):
        load_participant(str(tmp_path / "nobody.yaml"))
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(InvalidInputError, match=r"list\.yaml: <top level>.*a mapping"):
        load_participant(tmp_path / "list.yaml")


def test_builtin_files_validate_against_the_json_schema():
    import jsonschema

    from taskcentric.dressing.participant import _FOLDER
    from taskcentric.fileio import read_yaml
    from taskcentric.schemas.participant import ParticipantFile

    schema = ParticipantFile.model_json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    from importlib import resources

    folder = resources.files("taskcentric").joinpath(*_FOLDER)
    for p in folder.iterdir():
        if p.name.endswith(".yaml"):
            errors = list(validator.iter_errors(read_yaml(str(p))))
            assert not errors, (p.name, errors[0].message)
    bad = read_yaml(str(folder / "participant1.yaml"))
    bad["arm"]["forearm_lenght"] = bad["arm"].pop("forearm_length")
    assert any("forearm_lenght" in e.message for e in validator.iter_errors(bad))
