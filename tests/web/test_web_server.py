"""The page's server with FastAPI's TestClient: token, origin, validation, rate limit,
one controller, and a lost connection stopping motion."""

from __future__ import annotations

import json
import time

import pytest
from starlette.websockets import WebSocketDisconnect

from conftest import make_runner
from taskcentric.bedside.web.server import RATE_PER_S, create_app

TOKEN = "test-token-0123456789"
BASE = "http://127.0.0.1:8765"


@pytest.fixture
def client():
    from fastapi.testclient import TestClient

    runner = make_runner()
    app = create_app(runner, TOKEN)
    with TestClient(app, base_url=BASE) as c:
        c.runner = runner
        yield c


def connect(client, **headers):
    """A WebSocket as a page of this server opens it (TestClient's Host is 'testserver')."""
    return client.websocket_connect("/ws", headers={"host": "127.0.0.1:8765", **headers})


def hello(ws, token=TOKEN, watch=False):
    ws.send_text(json.dumps({"type": "hello", "token": token, "watch": watch}))
    return receive(ws, "welcome")


def receive(ws, kind, n=400):
    for _ in range(n):
        m = ws.receive()
        if m.get("text") is None:
            continue
        d = json.loads(m["text"])
        if d["type"] == kind:
            return d
    raise AssertionError(f"no {kind} message")


def answer(ws, msg_id, n=400):
    """The ack or error for message ``msg_id``."""
    for _ in range(n):
        m = ws.receive()
        if m.get("text") is None:
            continue
        d = json.loads(m["text"])
        if d["type"] in ("ack", "error") and d.get("id") == msg_id:
            return d
    raise AssertionError(f"no answer to {msg_id}")


def teleop_commands(runner):
    return [e for e in runner.system.trace.events
            if e["kind"] == "user" and e.get("command") == "teleop"]


def test_the_page_is_served_with_strict_headers(client):
    r = client.get("/")
    assert r.status_code == 200 and "RUN-STOP" in r.text
    assert "script-src 'self'" in r.headers["content-security-policy"]
    assert r.headers["referrer-policy"] == "no-referrer"
    for f in ("app.js", "style.css"):
        assert client.get(f"/static/{f}").status_code == 200


def test_without_the_token_nothing_is_read_or_moved(client):
    with connect(client) as ws:
        ws.send_text(json.dumps({"type": "step", "control": "hand.left.up", "size": "L"}))
        d = json.loads(ws.receive_text())
        assert d["fatal"] and "hello with the token" in d["message"]
        with pytest.raises(WebSocketDisconnect) as e:
            ws.receive_text()
        assert e.value.code == 4401
    with connect(client) as ws:
        ws.send_text(json.dumps({"type": "hello", "token": "guess"}))
        assert "wrong token" in json.loads(ws.receive_text())["message"]
        with pytest.raises(WebSocketDisconnect):
            ws.receive_text()
    time.sleep(0.3)
    assert teleop_commands(client.runner) == []
    assert not client.runner.system.latched


@pytest.mark.parametrize("headers", [
    {"origin": "http://evil.example"},
    {"origin": "http://127.0.0.1:9999"},  # another local page
    {"host": "evil.example:8765"},  # DNS rebinding
])
def test_a_foreign_origin_or_host_is_refused(client, headers):
    with pytest.raises(WebSocketDisconnect) as e:
        with connect(client, **headers) as ws:
            ws.receive_text()
    assert e.value.code == 1008


def test_the_servers_own_origin_is_accepted(client):
    with connect(client, origin=BASE) as ws:
        assert hello(ws)["role"] == "control"


def test_bad_messages_get_an_error_and_are_not_acted_on(client):
    with connect(client) as ws:
        hello(ws)
        bad = [
            {"type": "step", "control": "hand.left.up", "size": "XXL", "id": 1},
            {"type": "step", "control": "arm.fly", "id": 2},
            {"type": "teleop", "device": "arm", "translation": [1, 0, 0], "id": 3},
            {"type": "look_at", "u": -1, "v": 0.5, "id": 4},
            {"type": "step", "control": "hand.left.up", "extra": 1, "id": 5},
        ]
        for m in bad:
            ws.send_text(json.dumps(m))
            d = answer(ws, m["id"])
            assert d["type"] == "error" and d["message"]
        ws.send_text("{not json")
        assert "not JSON" in receive(ws, "error")["message"]
        ws.send_bytes(b"\x00\x01")
        assert "binary" in receive(ws, "error")["message"]
        # a good one after the bad ones is acted on
        ws.send_text(json.dumps({"type": "step", "control": "look.left", "size": "S",
                                 "id": 9}))
        assert answer(ws, 9)["type"] == "ack"
    assert [e["device"] for e in teleop_commands(client.runner)] == ["head"]


def test_commands_are_rate_limited_but_run_stop_never(client):
    with connect(client) as ws:
        hello(ws)
        n = int(2 * RATE_PER_S) + 30
        for i in range(n):
            ws.send_text(json.dumps({"type": "ping", "t": i, "id": i}))
        errors = 0
        for _ in range(4 * n):
            m = ws.receive()
            if m.get("text") is None:
                continue
            d = json.loads(m["text"])
            if d["type"] == "error" and "too many messages" in d["message"]:
                errors += 1
            if d["type"] in ("pong", "error") and d.get("id", d.get("t")) == n - 1:
                break
        assert errors >= 20
        ws.send_text(json.dumps({"type": "run_stop", "id": 100000}))
        assert answer(ws, 100000)["type"] == "ack"
    assert client.runner.system.latched


def test_one_page_controls_the_others_watch(client):
    with connect(client) as a:
        assert hello(a)["role"] == "control"
        with connect(client) as b:
            assert hello(b)["role"] == "watch"
            b.send_text(json.dumps({"type": "step", "control": "look.left", "id": 1}))
            assert "only watches" in answer(b, 1)["message"]
            b.send_text(json.dumps({"type": "take_control", "id": 2}))
            assert "another page controls" in answer(b, 2)["message"]
            # a watcher may always press RUN-STOP
            b.send_text(json.dumps({"type": "run_stop", "id": 3}))
            assert answer(b, 3)["type"] == "ack"
            assert client.runner.system.latched
            # the controller releases; the watcher takes over
            a.send_text(json.dumps({"type": "release_control", "id": 4}))
            assert answer(a, 4)["type"] == "ack"
            b.send_text(json.dumps({"type": "take_control", "id": 5}))
            assert answer(b, 5)["type"] == "ack"
            b.send_text(json.dumps({"type": "reset", "id": 6}))
            assert answer(b, 6)["type"] == "ack"
    assert teleop_commands(client.runner) == []


def test_a_lost_controller_stops_a_hold_and_latches_run_stop(client):
    runner = client.runner
    with connect(client) as ws:
        hello(ws)
        ws.send_text(json.dumps({"type": "hold", "control": "bed.head_rest.up", "size": "S",
                                 "id": 1}))
        assert answer(ws, 1)["type"] == "ack"
        time.sleep(0.3)
        assert runner.teleop.motion is not None
    # the page closed while the bed moved
    deadline = time.monotonic() + 2.0
    while not runner.system.latched and time.monotonic() < deadline:
        time.sleep(0.02)
    assert runner.system.latched and runner.teleop.motion is None
    assert "connection lost" in json.dumps(runner.system.trace.events[-5:])


def test_a_silent_controller_is_stopped_by_the_deadman(client):
    runner = client.runner
    with connect(client) as ws:
        hello(ws)
        ws.send_text(json.dumps({"type": "hold", "control": "spine.up", "size": "S", "id": 1}))
        assert answer(ws, 1)["type"] == "ack"
        t0 = time.monotonic()
        # neither pings nor hold refreshes: the hold's deadman (0.5 s) stops the torso,
        # then the connection's (1 s) notes the silence; nothing moved any more and no
        # task ran, so RUN-STOP need not latch
        while runner.teleop.motion is not None and time.monotonic() - t0 < 2.0:
            time.sleep(0.02)
        assert runner.teleop.motion is None and time.monotonic() - t0 < 0.9
        h = runner.system.robot.torso.state.position[0]
        while not runner.connection_note and time.monotonic() - t0 < 3.0:
            time.sleep(0.02)
        assert "no message" in runner.connection_note and time.monotonic() - t0 < 1.6
        assert runner.system.robot.torso.state.position[0] == pytest.approx(h, abs=2e-3)
        assert not runner.system.latched
