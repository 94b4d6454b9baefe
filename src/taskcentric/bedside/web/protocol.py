"""The wire protocol of the bedside page: every message, validated at the boundary.

The page and the server talk over one WebSocket (``/ws``). Text frames are JSON
objects with a ``type``; binary frames are camera images (see
:func:`pack_frame`).

Page -> server (each model below; anything else is answered with an ``error``
and never acted on):

* ``hello {token, watch}``: the first message; without the server's token the
  socket is closed and nothing else is read. ``watch`` asks to only watch.
* ``start {task}``, ``undo``, ``done``, ``confirm {yes}``: the task.
* ``run_stop``, ``reset``: RUN-STOP and its explicit reset.
* ``step {control, size}``: one step of a manual control (:data:`CONTROLS`).
* ``hold {control, size}``: press-and-hold; repeated at least every
  :data:`HOLD_DEADMAN_S` while held (the deadman), ended by ``release``.
* ``look_at {u, v}``, ``drive_toward {u, v, size}``: a click on the camera view at
  image coordinates ``u`` (left to right) and ``v`` (top to bottom) in [0, 1].
* ``take_control``, ``release_control``: one client controls, the others watch.
* ``ping {t}``: the heartbeat (the connection counts as lost after
  :data:`CONNECTION_DEADMAN_S` of silence).

Every message may carry an ``id`` (a whole number) that the server's ``ack``
or ``error`` repeats. A key repeated in an object is refused (``error``), never
resolved to one of its values.

Server -> page: ``welcome``, ``state`` (every control cycle), ``pressure``
(once a second), ``ack``, ``error``, ``pong``, ``role``.
"""

from __future__ import annotations

import json
import math
import struct
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from taskcentric.bedside.planning import MENU_TASKS

MAX_MESSAGE_BYTES = 4096
HOLD_DEADMAN_S = 0.5  # a hold not refreshed for this long stops [s] (the issue: <= 1 s)
CONNECTION_DEADMAN_S = 1.0  # the controlling page silent this long: motion stops [s]
PING_INTERVAL_S = 0.25  # how often the page sends its heartbeat [s]

SIZES = ("XS", "S", "M", "L")
STEP_M = {"XS": 0.015, "S": 0.04, "M": 0.11, "L": 0.25}  # original_system.md §8 (vci-www)
STEP_RAD = {"XS": math.pi / 18, "S": math.pi / 10, "M": math.pi / 5, "L": math.pi / 3}
DRIVE_SPEED = {"XS": 0.05, "S": 0.1, "M": 0.15, "L": 0.2}  # [m/s]; 0.2: the original's clamp
TURN_SPEED = {"XS": 0.15, "S": 0.25, "M": 0.4, "L": 0.5}  # [rad/s]

# the page's task menu: the original's labels (vci-www), their menu values and our tasks
TASK_MENU = (
    ("FEEDING", "Feed"), ("SHAVING", "Shaving"), ("BATHING", "Bathe lower legs"),
    ("DRESSING", "Arm hygiene"), ("WIPING_MOUTH", "Wipe mouth"),
    ("FOREHEAD", "Wipe forehead"), ("BLANKET", "Adjust blanket by knees"),
    ("SCRATCHING", "Wipe left knee"),
)
TASK_NAMES = {key: MENU_TASKS[key] for key, _ in TASK_MENU}

MODES = ("look", "spine", "left_hand", "right_hand", "drive", "bed")


def _controls() -> dict[str, dict[str, Any]]:
    """Every manual control: its mode, device, what it moves and its label.

    ``axis`` and ``sign`` say what a step does: a head pan/tilt, a torso height, a
    hand translation in the robot's base frame (x forward, y left, z up) or a wrist
    rotation about the tool's axes, a base motion in the base frame, a bed DoF.
    ``kind`` ``target`` points the head at a hand; ``posture`` moves an arm to its
    ready posture (:func:`~.teleop.ready_posture`). Those two act once: held, they
    act once too.
    """
    c: dict[str, dict[str, Any]] = {}

    def add(name, mode, device, axis, sign, label, kind="translate", side=None):
        c[name] = {"mode": mode, "device": device, "axis": axis, "sign": sign,
                   "label": label, "kind": kind, "side": side}

    for name, axis, sign, label in (("left", "pan", 1, "Look left"),
                                    ("right", "pan", -1, "Look right"),
                                    ("up", "tilt", -1, "Look up"),
                                    ("down", "tilt", 1, "Look down")):
        add(f"look.{name}", "look", "head", axis, sign, label, kind="rotate")
    for side in ("left", "right"):  # point the head at a hand (where the user works)
        add(f"look.hand_{side}", "look", "head", None, 0, f"Look at {side} hand",
            kind="target", side=side)
    add("spine.up", "spine", "torso", "z", 1, "Spine up")
    add("spine.down", "spine", "torso", "z", -1, "Spine down")
    for side in ("left", "right"):
        mode = f"{side}_hand"
        for name, axis, sign, label in (("forward", "x", 1, "Forward"), ("back", "x", -1, "Back"),
                                        ("left", "y", 1, "Left"), ("right", "y", -1, "Right"),
                                        ("up", "z", 1, "Up"), ("down", "z", -1, "Down")):
            add(f"hand.{side}.{name}", mode, "arm", axis, sign, label, side=side)
        for name, axis, sign, label in (("roll_left", "x", -1, "Roll left"),
                                        ("roll_right", "x", 1, "Roll right"),
                                        ("pitch_up", "y", -1, "Tip up"),
                                        ("pitch_down", "y", 1, "Tip down"),
                                        ("yaw_left", "z", 1, "Turn left"),
                                        ("yaw_right", "z", -1, "Turn right")):
            add(f"wrist.{side}.{name}", mode, "arm", axis, sign, label, kind="rotate",
                side=side)
        add(f"hand.{side}.ready", mode, "arm", None, 0, "Ready posture", kind="posture",
            side=side)
    for name, axis, sign, label in (("forward", "x", 1, "Forward"), ("back", "x", -1, "Back"),
                                    ("left", "y", 1, "Left"), ("right", "y", -1, "Right")):
        add(f"drive.{name}", "drive", "base", axis, sign, label)
    add("drive.turn_left", "drive", "base", "theta", 1, "Turn left", kind="rotate")
    add("drive.turn_right", "drive", "base", "theta", -1, "Turn right", kind="rotate")
    for dof, words in (("height", ("Bed up", "Bed down")),
                       ("head_rest", ("Head rest up", "Head rest down")),
                       ("leg_rest", ("Leg rest up", "Leg rest down"))):
        kind = "translate" if dof == "height" else "rotate"
        add(f"bed.{dof}.up", "bed", "bed", dof, 1, words[0], kind=kind)
        add(f"bed.{dof}.down", "bed", "bed", dof, -1, words[1], kind=kind)
    return c


CONTROLS: dict[str, dict[str, Any]] = _controls()
ControlName = Literal[tuple(CONTROLS)]  # type: ignore[valid-type]
TaskKey = Literal[tuple(TASK_NAMES)]  # type: ignore[valid-type]
Size = Literal["XS", "S", "M", "L"]
MessageId = Annotated[int, Field(ge=0, le=2**31 - 1)]
Unit = Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)]


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    id: MessageId | None = None


class Hello(_Message):
    type: Literal["hello"]
    token: Annotated[str, Field(max_length=200)]
    watch: bool = False


class Start(_Message):
    type: Literal["start"]
    task: TaskKey


class Confirm(_Message):
    type: Literal["confirm"]
    yes: bool


class Plain(_Message):
    """A message without data."""

    type: Literal["undo", "done", "run_stop", "reset", "take_control", "release_control",
                  "release"]


class StepControl(_Message):
    type: Literal["step", "hold"]
    control: ControlName
    size: Size = "S"


class Click(_Message):
    type: Literal["look_at", "drive_toward"]
    u: Unit
    v: Unit
    size: Size = "S"


class Ping(_Message):
    type: Literal["ping"]
    t: Annotated[float, Field(allow_inf_nan=False)] = 0.0


ClientMessage = Annotated[Hello | Start | Confirm | Plain | StepControl | Click | Ping,
                          Field(discriminator="type")]
_ADAPTER: TypeAdapter[Any] = TypeAdapter(ClientMessage)


class ProtocolError(ValueError):
    """A message the server does not act on, with what was wrong (one line)."""

    def __init__(self, message: str, msg_id: int | None = None) -> None:
        super().__init__(message)
        self.msg_id = msg_id


class _DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """``json.loads``'s object hook: the object, or :class:`_DuplicateKey` (JSON allows
    a repeated key and Python keeps the last one, which another reader of the same
    text need not)."""
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set[str] = set()
        for k, _ in pairs:
            if k in seen:
                raise _DuplicateKey(k)
            seen.add(k)
    return out


def parse_message(text: str | bytes) -> BaseModel:
    """Validate one text frame; a :class:`ProtocolError` naming the problem otherwise."""
    if isinstance(text, bytes):
        raise ProtocolError("binary messages are not accepted; send JSON text")
    if len(text.encode("utf-8", "replace")) > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"message longer than {MAX_MESSAGE_BYTES} bytes")
    try:
        raw = json.loads(text, object_pairs_hook=_unique_keys)
    except _DuplicateKey as e:
        raise ProtocolError(f"duplicate key {e.key[:60]!r}: a key may appear once in an "
                            "object") from None
    except (ValueError, RecursionError):
        raise ProtocolError("not JSON") from None
    msg_id = raw.get("id") if isinstance(raw, dict) else None
    msg_id = msg_id if isinstance(msg_id, int) and not isinstance(msg_id, bool) else None
    if not isinstance(raw, dict) or "type" not in raw:
        raise ProtocolError("a message is a JSON object with a 'type'", msg_id)
    try:
        return _ADAPTER.validate_python(raw)
    except ValidationError as e:
        err = e.errors()[0]
        where = ".".join(str(p) for p in err.get("loc", ()) if p != raw.get("type"))
        text_ = err.get("msg", "invalid")
        if err.get("type") == "union_tag_invalid":
            text_ = "unknown type; expected one of: " + ", ".join(sorted(_types()))
        elif err.get("type") == "literal_error":
            text_ = err["msg"]
        raise ProtocolError(f"{where or 'message'}: {text_}", msg_id) from None


def _types() -> set[str]:
    out: set[str] = set()
    for m in (Hello, Start, Confirm, Plain, StepControl, Click, Ping):
        out |= set(m.model_fields["type"].annotation.__args__)  # type: ignore[union-attr]
    return out


FRAME_MAGIC = b"TCF1"
_HEADER = struct.Struct("<4sIddHH")  # magic, seq, wall time [s], sim time [s], w, h


def pack_frame(jpeg: bytes, seq: int, wall_s: float, sim_s: float, width: int,
               height: int) -> bytes:
    """A binary camera frame: a 28-byte header (magic ``TCF1``, sequence number,
    capture wall time [s since the epoch], simulated time [s], width, height;
    little-endian) and the JPEG."""
    return _HEADER.pack(FRAME_MAGIC, seq & 0xFFFFFFFF, wall_s, sim_s, width, height) + jpeg


def unpack_frame(data: bytes) -> tuple[dict[str, float], bytes]:
    """``(header, jpeg)`` of a frame made by :func:`pack_frame`."""
    magic, seq, wall, sim, w, h = _HEADER.unpack_from(data)
    if magic != FRAME_MAGIC:
        raise ProtocolError("not a camera frame")
    return {"seq": seq, "wall_s": wall, "sim_s": sim, "width": w, "height": h}, \
        data[_HEADER.size:]


def welcome(role: str) -> dict[str, Any]:
    """The first message to an authenticated page: its role and everything it lists."""
    return {
        "type": "welcome", "role": role,
        "tasks": [{"key": k, "label": label, "task": TASK_NAMES[k]} for k, label in TASK_MENU],
        "modes": list(MODES), "sizes": list(SIZES),
        "step_m": STEP_M, "step_deg": {k: math.degrees(v) for k, v in STEP_RAD.items()},
        "controls": {k: {"mode": v["mode"], "label": v["label"], "kind": v["kind"]}
                     for k, v in CONTROLS.items()},
        "hold_deadman_s": HOLD_DEADMAN_S, "ping_interval_s": PING_INTERVAL_S,
        "connection_deadman_s": CONNECTION_DEADMAN_S,
    }
