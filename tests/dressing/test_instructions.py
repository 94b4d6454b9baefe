"""The instruction sheet: pose words checked by hand, the page's structure and accessibility."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from taskcentric.dressing.instructions import describe_pose, what_happens, write_instructions
from taskcentric.dressing.participant import load_participant
from taskcentric.errors import InvalidInputError


# ---------------------------------------------------------------------- describe_pose
def test_straight_ahead_at_shoulder_height():
    words = describe_pose("right", (90, 90, 0, 0))
    assert "right arm straight ahead" in words
    assert "shoulder height" in words
    assert "elbow straight" in words
    assert "below" not in words and "left" not in words


def test_hanging_down_by_the_side():
    words = describe_pose("right", (90, 0, 0, 0))
    assert "hang down by your side" in words
    assert "elbow straight" in words


def test_left_arm_says_left_and_out_to_the_side():
    # q = 0: the T-pose, straight out to the side, level
    words = describe_pose("left", (0, 0, 0, 0))
    assert "left arm out to the side" in words
    assert "shoulder height" in words
    assert "right" not in words


def test_forward_below_shoulder_height_elbow_a_little():
    # (90, 60, 0, 20): raised forward 60 deg from hanging = 30 deg below the shoulder;
    # the forearm 30 - 20 = 10 deg below horizontal, straight ahead
    words = describe_pose("right", (90, 60, 0, 20))
    assert "right upper arm straight ahead" in words
    assert "about 30° below shoulder height" in words
    assert "elbow a little (about 20°)" in words
    assert "forearm points straight ahead and slightly down (about 10°)" in words


def test_elbow_right_angle_forearm_forward_level():
    # upper arm hanging, elbow 90: the forearm points forward, level
    words = describe_pose("left", (90, 0, 0, 90))
    assert "left upper arm hang down by your side" in words
    assert "right angle (90°)" in words
    assert "forearm points straight ahead, level" in words


def test_internal_rotation_turns_the_forearm_across_the_body():
    words = describe_pose("right", (90, 0, 90, 90))
    assert "forearm points across your body" in words


def test_forearm_pointing_up():
    # upper arm level straight ahead, elbow 90 with shoulder_x 45: forearm 45 deg up,
    # across the body (worked out from R = Rx(-45) Rz(-90) applied to the forearm's +x)
    words = describe_pose("left", (45, 90, 0, 90))
    assert "straight ahead to shoulder height" in words
    assert "across your body and up (about 45°)" in words


def test_in_between_direction_and_halfway_elbow():
    words = describe_pose("left", (60, 30, 0, 45))
    assert "in between" in words
    assert "about 50° below shoulder height" in words  # 48.6 deg rounded to 5
    assert "about halfway (about 45°)" in words


def test_strong_bend():
    assert "strongly (about 130°)" in describe_pose("right", (90, 90, 0, 130))


def test_bad_side_and_angles():
    with pytest.raises(InvalidInputError):
        describe_pose("middle", (0, 0, 0, 0))
    with pytest.raises(InvalidInputError):
        describe_pose("left", (0, 0, 0))


def test_what_happens_words():
    assert "up to the elbow" in what_happens("left", "forearm")
    assert "left sleeve" in what_happens("left", "forearm")
    assert "shoulder" in what_happens("right", "upper_arm")
    with pytest.raises(InvalidInputError):
        what_happens("right", "leg")


# ---------------------------------------------------------------------- the page
def _plan() -> dict:
    def sub(arm, subtask, q):
        return {"arm": arm, "subtask": subtask,
                "arm_angles_deg": dict(zip(("shoulder_x", "shoulder_y", "shoulder_z", "elbow"),
                                           q, strict=True)),
                "base": {"x": 0.7, "y": -0.9 if arm == "right" else 0.9, "theta": 3.14},
                "torso": 0.3, "waypoints": [], "gripper_waypoints": [], "joint_path": [],
                "reach": 1.0, "manipulability": 0.1, "torque_cost": 1.0, "feasible": True}
    return {"format": "taskcentric-dressing-plan/1",
            "participant": {"name": "male_50th", "file": None}, "robot_arm": "right",
            "subtasks": [sub("right", "forearm", (90, 60, 0, 20)),
                         sub("right", "upper_arm", (80, 50, 0, 10)),
                         sub("left", "whole_arm", (90, 90, 0, 0))],
            "command": "test"}


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.headings: list[tuple[int, str]] = []
        self.imgs: list[dict] = []
        self.urls: list[str] = []
        self.lang = None
        self._h: int | None = None
        self._text = ""

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "html":
            self.lang = a.get("lang")
        if re.fullmatch(r"h[1-6]", tag):
            self._h, self._text = int(tag[1]), ""
        if tag == "img":
            self.imgs.append(a)
        for k in ("src", "href"):
            if k in a:
                self.urls.append(a[k])

    def handle_data(self, data):
        if self._h is not None:
            self._text += data

    def handle_endtag(self, tag):
        if self._h is not None and tag == f"h{self._h}":
            self.headings.append((self._h, self._text.strip()))
            self._h = None


def _pictures(tmp_path: Path, plan: dict) -> dict[str, list[str]]:
    pics = {}
    for i, s in enumerate(plan["subtasks"]):
        names = [f"subtask{i + 1}_{s['arm']}_{s['subtask']}_{v}.png"
                 for v in ("front", "side", "top", "views")]
        for n in names:
            (tmp_path / n).write_bytes(b"\x89PNG\r\n\x1a\n")  # existence is what counts here
        pics[f"subtask{i + 1}"] = names
    return pics


def test_page_has_every_step_headings_in_order_and_alt_text(tmp_path):
    plan = _plan()
    pics = _pictures(tmp_path, plan)
    path = write_instructions(plan, load_participant("male_50th"), pics, tmp_path)
    assert path == tmp_path / "instructions.html"
    text = path.read_text(encoding="utf-8")
    page = _Page()
    page.feed(text)
    assert page.lang == "en"
    levels = [h for h, _ in page.headings]
    assert levels[0] == 1 and levels.count(1) == 1
    for a, b in zip(levels, levels[1:]):
        assert b <= a + 1, f"heading level jumps from h{a} to h{b}"
    titles = [t for h, t in page.headings if h == 2]
    steps = [t for t in titles if t.startswith("Step")]
    assert steps == ["Step 1: right forearm", "Step 2: right upper arm", "Step 3: left whole arm"]
    # the pose words of each step are on the page
    for s in plan["subtasks"]:
        q = [s["arm_angles_deg"][k] for k in ("shoulder_x", "shoulder_y", "shoulder_z", "elbow")]
        assert describe_pose(s["arm"], q).replace("'", "&#x27;") in text
    # 3 views per step shown (the combined figure is linked), each with a describing alt
    assert len(page.imgs) == 9
    for img in page.imgs:
        alt = img.get("alt", "")
        assert len(alt) > 40 and ("upper arm" in alt or " arm" in alt)
        assert (tmp_path / img["src"]).is_file()
    assert "Step 3" in text and "left arm" in page.imgs[-1]["alt"]
    # safety: the 10 N stop and the spoken stop
    assert "10 newtons" in text and "stop" in text
    # no external resources: every URL relative or a fragment
    for u in page.urls:
        assert not re.match(r"^[a-z]+:", u) and not u.startswith("//"), u
    assert "http://" not in text and "https://" not in text and "<script" not in text
    assert "@media print" in text


def test_missing_pictures_are_left_out(tmp_path):
    plan = _plan()
    pics = {"subtask1": ["subtask1_right_forearm_front.png"]}  # not written
    text = write_instructions(plan, load_participant("male_50th"), pics, tmp_path).read_text()
    assert "<img" not in text
    assert text.count("No pictures for this step.") == 3


def test_bad_plan_is_invalid_input(tmp_path):
    p = load_participant("male_50th")
    with pytest.raises(InvalidInputError):
        write_instructions({"subtasks": []}, p, {}, tmp_path)
    bad = _plan()
    bad["subtasks"][0]["arm"] = "middle"
    with pytest.raises(InvalidInputError):
        write_instructions(bad, p, {}, tmp_path)
