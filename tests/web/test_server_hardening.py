"""The page's server against the probes of issue 21 (its "small things"): Host checked on
every route, an invalid UTF-8 frame logged in one line, idle and slow connections
closed, a connection cap, SIGTERM as Ctrl-C, IPv6 links bracketed, duplicate JSON keys
refused. Raw sockets where a client library would tidy up what a hostile one sends."""

from __future__ import annotations

import json
import logging
import os
import selectors
import signal
import socket
import struct
import subprocess
import sys
import time
from importlib import resources

import pytest

from conftest import make_runner
from taskcentric.bedside.web.protocol import ProtocolError, parse_message
from taskcentric.bedside.web.server import BackgroundServer, create_app

STATIC = resources.files("taskcentric.bedside.web") / "static"


# ------------------------------------------------------------------ raw HTTP and WebSocket
def _connect(port: int, host: str = "127.0.0.1", timeout: float = 5.0) -> socket.socket:
    return socket.create_connection((host, port), timeout=timeout)


def _read_all(s: socket.socket, limit_s: float = 5.0) -> bytes:
    data, deadline = b"", time.monotonic() + limit_s
    while time.monotonic() < deadline:
        try:
            chunk = s.recv(65536)
        except (ConnectionResetError, TimeoutError):
            break
        if not chunk:
            break
        data += chunk
    return data


def http_get(port: int, path: str, host: str | None, *, addr: str = "127.0.0.1",
             extra: str = "") -> tuple[int, bytes]:
    """``(status, body)`` of one ``GET`` with this ``Host`` (None: an HTTP/1.0 request
    without one)."""
    with _connect(port, addr) as s:
        head = (f"GET {path} HTTP/1.1\r\nHost: {host}\r\n" if host is not None
                else f"GET {path} HTTP/1.0\r\n")
        s.sendall(f"{head}{extra}Connection: close\r\n\r\n".encode())
        data = _read_all(s)
    status_line, _, rest = data.partition(b"\r\n")
    return int(status_line.split()[1]), rest.partition(b"\r\n\r\n")[2]


def ws_open(port: int) -> socket.socket:
    """A WebSocket to ``/ws`` as a program opens it (no Origin), past its handshake."""
    s = _connect(port)
    s.sendall((f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
               "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
               "Sec-WebSocket-Version: 13\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        chunk = s.recv(1)
        assert chunk, "the server closed the handshake"
        head += chunk
    assert head.startswith(b"HTTP/1.1 101"), head
    return s


def ws_send(s: socket.socket, payload: bytes, opcode: int = 0x1) -> None:
    """One masked frame (a client's must be) with ``payload`` as it is, valid or not."""
    mask = os.urandom(4)
    n = len(payload)
    size = bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack("!H", n)
    s.sendall(bytes([0x80 | opcode]) + size + mask
              + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))


def _exactly(s: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = s.recv(n - len(data))
        if not chunk:
            raise ConnectionError("closed")
        data += chunk
    return data


def ws_frame(s: socket.socket) -> tuple[int, bytes]:
    """``(opcode, payload)`` of the server's next frame (unmasked)."""
    b0, b1 = _exactly(s, 2)
    n = b1 & 0x7F
    if n == 126:
        n = struct.unpack("!H", _exactly(s, 2))[0]
    elif n == 127:
        n = struct.unpack("!Q", _exactly(s, 8))[0]
    return b0 & 0x0F, _exactly(s, n)


def ws_hello(s: socket.socket, token: str) -> None:
    ws_send(s, json.dumps({"type": "hello", "token": token}).encode())
    for _ in range(400):
        op, data = ws_frame(s)
        if op == 0x1 and json.loads(data)["type"] == "welcome":
            return
    raise AssertionError("no welcome")


# ------------------------------------------------------------------ Host on every route
@pytest.fixture(scope="module")
def server():
    with BackgroundServer(make_runner()) as srv:
        yield srv


@pytest.mark.parametrize("path, marker", [("/", b"RUN-STOP"), ("/static/app.js", b"token")])
@pytest.mark.parametrize("host", [
    "evil.example:{port}",  # DNS rebinding: the attacker's name, our address
    "localhost.evil.example:{port}",
    "127.0.0.1:{other}",  # our name, another port
    "127.0.0.1",  # no port: port 80
    "::1:{port}",  # IPv6 without its brackets
    "127.0.0.1:{port}x",
    None,  # HTTP/1.0 without a Host
])
def test_a_foreign_host_gets_none_of_the_page(server, path, marker, host):
    assert marker in (STATIC / "index.html" if path == "/" else STATIC / "app.js").read_bytes()
    if host is not None:
        host = host.format(port=server.port, other=server.port % 65535 + 1)
    status, body = http_get(server.port, path, host)
    assert status in (400, 421), (host, status)
    assert marker not in body and len(body) < 200


def test_only_the_servers_own_names_are_served(server):
    for host in ("127.0.0.1:{port}", "localhost:{port}", "LocalHost:{port}"):
        for path, marker in (("/", b"RUN-STOP"), ("/static/app.js", b"token")):
            status, body = http_get(server.port, path, host.format(port=server.port))
            assert status == 200 and marker in body
    assert http_get(server.port, "/", "attacker.example")[0] == 421


def test_a_second_host_header_is_refused():
    from fastapi.testclient import TestClient

    app = create_app(make_runner(), "t0ken", port=8765)
    with TestClient(app, base_url="http://127.0.0.1:8765") as client:
        assert client.get("/").status_code == 200
        r = client.get("/", headers=[("host", "127.0.0.1:8765"), ("host", "evil.example")])
        assert r.status_code == 421 and "RUN-STOP" not in r.text


# ------------------------------------------------------------------ protocol errors in one line
class _Records(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


def test_an_invalid_utf8_frame_is_one_log_line_and_a_1007(server, caplog):
    records = _Records()
    uvicorn_log = logging.getLogger("uvicorn")  # uvicorn's loggers do not reach the root's
    uvicorn_log.addHandler(records)
    try:
        with ws_open(server.port) as bad:
            ws_hello(bad, server.token)
            ws_send(bad, b'{"type": "ping", "t": "\xff\xfe"}')
            code = None
            deadline = time.monotonic() + 5.0
            while code is None and time.monotonic() < deadline:
                op, data = ws_frame(bad)
                if op == 0x8:
                    code = struct.unpack("!H", data[:2])[0]
            assert code == 1007
        # the server goes on serving the others
        with ws_open(server.port) as good:
            ws_hello(good, server.token)
        assert http_get(server.port, "/", f"127.0.0.1:{server.port}")[0] == 200
        time.sleep(0.2)
    finally:
        uvicorn_log.removeHandler(records)
    every = list({id(r): r for r in records.records + caplog.records}.values())
    assert all(r.exc_info is None and not r.exc_text for r in every), \
        [r.getMessage() for r in every if r.exc_info]
    formatted = "\n".join(logging.Formatter().format(r) for r in every)
    assert "Traceback" not in formatted
    utf8 = [r.getMessage() for r in every if "UTF-8" in r.getMessage()]
    assert len(utf8) == 1 and "\n" not in utf8[0] and "1007" in utf8[0]


# ------------------------------------------------------------------ idle and slow connections
def test_fifty_slow_header_connections_are_closed_and_a_page_is_still_served():
    timeout = 1.0
    with BackgroundServer(make_runner(), header_timeout_s=timeout) as srv:
        request = (f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{srv.port}\r\nX-Slow: "
                   + "a" * 400).encode()  # never finished at a byte per 50 ms
        slow = [_connect(srv.port) for _ in range(50)]
        opened = time.monotonic()
        sel = selectors.DefaultSelector()
        for s in slow:
            s.setblocking(False)
            sel.register(s, selectors.EVENT_READ)
        closed: dict[socket.socket, float] = {}
        latencies: list[float] = []
        i, next_get = 0, opened + 0.05
        try:
            while len(closed) < len(slow) and time.monotonic() < opened + 3 * timeout + 2:
                for s in slow:  # slowloris: one more byte of the headers on each
                    if s not in closed:
                        try:
                            s.send(request[i:i + 1])
                        except OSError:
                            pass  # closed: the selector says when
                i += 1
                for key, _ in sel.select(timeout=0.05):
                    try:
                        eof = key.fileobj.recv(65536) == b""
                    except ConnectionResetError:
                        eof = True
                    except BlockingIOError:
                        eof = False
                    if eof:
                        closed[key.fileobj] = time.monotonic() - opened
                        sel.unregister(key.fileobj)
                now = time.monotonic()
                if now >= next_get and now < opened + 0.8 * timeout and not closed:
                    t0 = time.perf_counter()
                    status, body = http_get(srv.port, "/static/app.js",
                                            f"127.0.0.1:{srv.port}")
                    latencies.append(time.perf_counter() - t0)
                    assert status == 200 and b"token" in body
                    next_get = now + 0.05
        finally:
            for s in slow:
                s.close()
        print(f"\n50 slow connections closed {min(closed.values(), default=0):.2f}-"
              f"{max(closed.values(), default=0):.2f} s after opening (timeout {timeout} s); "
              f"the page meanwhile: {len(latencies)} GETs, median "
              f"{1e3 * sorted(latencies)[len(latencies) // 2]:.1f} ms, max "
              f"{1e3 * max(latencies):.1f} ms")
        assert len(closed) == 50, f"{50 - len(closed)} slow connections still open"
        assert timeout - 0.1 <= min(closed.values()) and max(closed.values()) <= timeout + 0.6
        assert len(latencies) >= 5 and max(latencies) < 0.5


def _is_closed(s: socket.socket) -> bool:
    """Whether the server closed ``s`` (non-blocking; what it sent is dropped)."""
    try:
        return s.recv(65536) == b""
    except BlockingIOError:
        return False
    except ConnectionResetError:
        return True


def test_idle_connections_are_closed_within_their_timeouts():
    with BackgroundServer(make_runner(), header_timeout_s=2.0, keepalive_s=1.0) as srv:
        silent = _connect(srv.port)  # connects, sends nothing
        t_silent = time.monotonic()
        kept, trickle = _connect(srv.port), _connect(srv.port)
        for s in (kept, trickle):  # one whole request, then keep-alive
            s.sendall(f"GET /static/style.css HTTP/1.1\r\nHost: 127.0.0.1:{srv.port}\r\n\r\n"
                      .encode())
            head = b""
            while b"\r\n\r\n" not in head:
                head += s.recv(1)
            assert head.startswith(b"HTTP/1.1 200")
            length = next(int(v) for k, _, v in (line.partition(b": ")
                                                 for line in head.split(b"\r\n"))
                          if k.lower() == b"content-length")
            _exactly(s, length)
        t_kept = time.monotonic()
        # then the next request's headers a byte at a time on one of them (each byte
        # would restart uvicorn's keep-alive timer)
        slowly = b"GET / HTTP/1.1\r\nHost: x\r\nX-Slow: " + b"a" * 100
        starts = {"silent": (silent, t_silent), "keep-alive": (kept, t_kept),
                  "trickling": (trickle, t_kept)}
        ends: dict[str, float] = {}
        for s, _ in starts.values():
            s.setblocking(False)
        for i in range(80):  # 4 s at most
            if "trickling" not in ends:
                try:
                    trickle.send(slowly[i:i + 1])
                except OSError:
                    pass  # closed: seen below
            for name, (s, t0) in starts.items():
                if name not in ends and _is_closed(s):
                    ends[name] = time.monotonic() - t0
            if len(ends) == len(starts):
                break
            time.sleep(0.05)
        for s, _ in starts.values():
            s.close()
    print(f"\nclosed after [s]: {ends} (timeouts: headers 2.0, keep-alive 1.0)")
    assert 1.9 <= ends.get("silent", 99) <= 2.6
    assert 0.9 <= ends.get("keep-alive", 99) <= 1.6
    assert 1.9 <= ends.get("trickling", 99) <= 2.6


def test_past_the_cap_a_connection_gets_503_until_one_closes():
    with BackgroundServer(make_runner(), max_connections=8, header_timeout_s=30.0) as srv:
        held = [_connect(srv.port) for _ in range(8)]
        time.sleep(0.2)
        with _connect(srv.port) as extra:
            assert _read_all(extra).startswith(b"HTTP/1.1 503")
        held.pop().close()
        status = None
        for _ in range(40):  # until the server has seen the close
            status = http_get(srv.port, "/", f"127.0.0.1:{srv.port}")[0]
            if status == 200:
                break
            time.sleep(0.05)
        for s in held:
            s.close()
    assert status == 200


# ------------------------------------------------------------------ the real command
def _serve(tmp_path, *argv: str) -> tuple[subprocess.Popen, str]:
    """``taskcentric bedside serve`` in a subprocess, and the link it printed."""
    env = {**os.environ, "TASKCENTRIC_CACHE": str(tmp_path / "cache")}
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from taskcentric.cli import main; "
         "sys.exit(main())", "bedside", "serve", "--port", "0", "--camera-fps", "0", *argv],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        if "http://" in line:
            return proc, line.strip()
    proc.kill()
    raise AssertionError(f"no link: {proc.stderr.read()}")


def _stop(proc: subprocess.Popen, sig: int) -> tuple[int, str, str]:
    proc.send_signal(sig)
    try:
        rc = proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return rc, proc.stdout.read(), proc.stderr.read()


def test_sigterm_stops_like_ctrl_c(tmp_path):
    websockets = pytest.importorskip("websockets.sync.client")
    proc, url = _serve(tmp_path)
    try:
        base, token = url.split("/?token=")
        with websockets.connect(base.replace("http://", "ws://") + "/ws") as ws:
            ws.send(json.dumps({"type": "hello", "token": token}))
            assert json.loads(ws.recv(timeout=10))["type"] == "welcome"
            ws.send(json.dumps({"type": "hold", "control": "bed.head_rest.up", "id": 1}))
            time.sleep(0.3)  # the bed moves while the server is told to stop
            rc, out, err = _stop(proc, signal.SIGTERM)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert rc == 0, (rc, out, err)
    assert "stopped: every motion halted, the server closed" in out
    assert "Traceback" not in err


def _ipv6_loopback() -> bool:
    if not socket.has_ipv6:
        return False
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_STREAM) as s:
            s.bind(("::1", 0))
        return True
    except OSError:
        return False


@pytest.mark.skipif(not _ipv6_loopback(), reason="no IPv6 loopback on this machine")
def test_an_ipv6_host_gets_a_bracketed_link_and_its_own_origin(tmp_path):
    websockets = pytest.importorskip("websockets.sync.client")
    proc, url = _serve(tmp_path, "--host", "::1")
    try:
        assert url.startswith("http://[::1]:"), url
        base, token = url.split("/?token=")
        port = int(base.rsplit(":", 1)[1])
        assert http_get(port, "/", f"[::1]:{port}", addr="::1")[0] == 200
        assert http_get(port, "/", f"[::1]:{port % 65535 + 1}", addr="::1")[0] == 421
        with websockets.connect(base.replace("http://", "ws://") + "/ws",
                                origin=f"http://[::1]:{port}") as ws:
            ws.send(json.dumps({"type": "hello", "token": token}))
            assert json.loads(ws.recv(timeout=10))["type"] == "welcome"
        rc, out, _ = _stop(proc, signal.SIGINT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert rc == 0 and "stopped:" in out


# ------------------------------------------------------------------ duplicate keys
@pytest.mark.parametrize("text, key", [
    ('{"type": "ping", "type": "run_stop"}', "type"),
    ('{"type": "step", "control": "look.left", "control": "hand.left.up"}', "control"),
    ('{"type": "hello", "token": "a", "watch": true, "watch": false}', "watch"),
    ('{"type": "ping", "t": 1, "id": 1, "id": 2}', "id"),
    ('{"type": "ping", "t": {"a": 1, "a": 2}}', "a"),
])
def test_duplicate_keys_are_refused_by_name(text, key):
    with pytest.raises(ProtocolError, match=f"duplicate key '{key}'"):
        parse_message(text)


def test_a_message_with_a_duplicate_key_is_never_acted_on():
    from fastapi.testclient import TestClient

    runner = make_runner()
    with TestClient(create_app(runner, "t0ken"), base_url="http://127.0.0.1:8765") as client:
        with client.websocket_connect("/ws", headers={"host": "127.0.0.1:8765"}) as ws:
            ws.send_text(json.dumps({"type": "hello", "token": "t0ken"}))
            sent = ['{"type": "step", "control": "look.left", "control": "hand.left.up"}',
                    '{"type": "ping", "type": "run_stop"}']
            for text in sent:
                ws.send_text(text)
            errors = []
            for _ in range(400):
                m = ws.receive()
                if m.get("text") is None:
                    continue
                d = json.loads(m["text"])
                assert d["type"] not in ("ack", "pong"), d
                if d["type"] == "error":
                    errors.append(d["message"])
                    if len(errors) == len(sent):
                        break
            time.sleep(0.2)  # a control cycle or two: whatever was queued has run
            assert not runner.system.latched  # (the server's stop latches it, later)
            assert not [e for e in runner.system.trace.events
                        if e["kind"] == "user" and e.get("command") == "teleop"]
    assert [e.split(":")[0] for e in errors] == ["duplicate key 'control'",
                                                 "duplicate key 'type'"]
