"""The wire protocol: every page message validated, bad ones named, frames round-trip."""

from __future__ import annotations

import json

import pytest

from taskcentric.bedside.planning import MENU_TASKS
from taskcentric.bedside.web.protocol import (
    CONTROLS,
    MAX_MESSAGE_BYTES,
    MODES,
    STEP_M,
    TASK_NAMES,
    ProtocolError,
    pack_frame,
    parse_message,
    unpack_frame,
    welcome,
)
from taskcentric.bedside.web.server import TokenBucket
from taskcentric.tasks import load_task


def test_good_messages_parse():
    m = parse_message(json.dumps({"type": "step", "control": "hand.left.up", "size": "XS",
                                  "id": 3}))
    assert (m.type, m.control, m.size, m.id) == ("step", "hand.left.up", "XS", 3)
    assert parse_message('{"type": "look_at", "u": 0, "v": 1}').u == 0.0
    assert parse_message('{"type": "confirm", "yes": false}').yes is False
    assert parse_message('{"type": "start", "task": "SCRATCHING"}').task == "SCRATCHING"


@pytest.mark.parametrize("text, pattern", [
    ("not json", "not JSON"),
    ("[1, 2]", "JSON object with a 'type'"),
    ('{"type": "fly"}', "unknown type; expected one of: .*run_stop"),
    ('{"type": "step", "control": "hand.left.sideways"}', "control: Input should be"),
    ('{"type": "step", "control": "hand.left.up", "size": "XL"}', "size"),
    ('{"type": "step", "control": "hand.left.up", "speed": 9}', "speed: Extra inputs"),
    ('{"type": "look_at", "u": 1.5, "v": 0.5}', "u: Input should be less than or equal to 1"),
    ('{"type": "look_at", "u": NaN, "v": 0.5}', "u"),
    ('{"type": "confirm", "yes": "yes"}', "yes: Input should be a valid boolean"),
    ('{"type": "start", "task": "DANCING"}', "task"),
    ('{"type": "start", "task": "FEEDING", "id": true}', "id"),
    ('{"type": "hello", "token": 5}', "token"),
])
def test_bad_messages_are_named(text, pattern):
    with pytest.raises(ProtocolError, match=pattern):
        parse_message(text)


def test_error_keeps_the_message_id_and_refuses_long_or_binary():
    with pytest.raises(ProtocolError) as e:
        parse_message('{"type": "look_at", "u": 3, "v": 0, "id": 41}')
    assert e.value.msg_id == 41
    with pytest.raises(ProtocolError, match="longer than"):
        parse_message(json.dumps({"type": "ping", "t": 1, "pad": "x" * MAX_MESSAGE_BYTES}))
    with pytest.raises(ProtocolError, match="binary"):
        parse_message(b'{"type": "ping"}')


def test_every_menu_task_exists_and_every_mode_has_controls():
    assert set(TASK_NAMES.values()) == set(MENU_TASKS.values())
    for task in TASK_NAMES.values():
        assert load_task(task).n_goals > 0
    assert {c["mode"] for c in CONTROLS.values()} == set(MODES)
    # the original's step sizes [m]
    assert STEP_M == {"XS": 0.015, "S": 0.04, "M": 0.11, "L": 0.25}
    w = welcome("control")
    assert len(w["tasks"]) == 8 and set(w["controls"]) == set(CONTROLS)


def test_frames_round_trip():
    data = pack_frame(b"\xff\xd8jpeg", 7, 1234.5, 6.7, 480, 360)
    header, jpeg = unpack_frame(data)
    assert header == {"seq": 7, "wall_s": 1234.5, "sim_s": 6.7, "width": 480, "height": 360}
    assert jpeg == b"\xff\xd8jpeg"
    with pytest.raises(ProtocolError):
        unpack_frame(b"XXXX" + data[4:])


def test_token_bucket_limits_the_rate():
    b = TokenBucket(rate=10.0, burst=5.0, tokens=5.0, stamp=0.0)
    assert [b.take(0.0) for _ in range(6)] == [True] * 5 + [False]
    assert b.take(0.1) and not b.take(0.1)  # 10 a second: one more after 0.1 s
    assert sum(b.take(10.0) for _ in range(20)) == 5  # never more than the burst
