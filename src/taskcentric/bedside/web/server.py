"""The bedside page's server: FastAPI, one WebSocket, one system.

:func:`create_app` serves the page (``/``, ``/static/...``; no build step) and
the WebSocket ``/ws`` over a :class:`~.runner.BedsideRunner`. Security, as the
issue asks:

* the server listens on loopback unless told otherwise (:func:`serve`);
* every request's ``Host`` must be a loopback name with the server's port when
  bound to loopback (against DNS rebinding): any other gets ``421`` and none of
  the page; the WebSocket also checks ``Origin`` (a browser's page must come
  from this server; a missing ``Origin``, from a program, is let through to
  the token check);
* a connection's first message must be ``hello`` with the token printed at
  start (compared in constant time), or it is closed and nothing is read. The
  token is the session's secret, not a one-time code: it is good for as long
  as the server runs, for every page opened with the link and for each of
  their reconnections (a page reconnects with it after a network blip); anyone
  who has it can move the robot, and a restart makes a new one;
* a request's headers must arrive within :data:`HEADER_TIMEOUT_S` (slowloris),
  an idle keep-alive connection is closed after :data:`KEEPALIVE_S`, and past
  :data:`MAX_CONNECTIONS` open connections a new one gets ``503``;
* every message is validated by :mod:`.protocol`; a bad one gets an ``error``
  and is never acted on;
* each connection has a token bucket (:data:`RATE_PER_S`, :data:`BURST`);
  RUN-STOP is never limited, and any authenticated page may press it;
* one page controls, the others watch; a watcher takes control only when no
  one has it. The controlling page's silence for :data:`DEADMAN_FIRE_S`, its
  disconnection or its release of control stops every motion within
  :data:`~.protocol.CONNECTION_DEADMAN_S` of its last message (RUN-STOP latches
  if anything moved or the task was running) and drops a Start that has not
  begun; while the silence lasts, anything that would move or start is stopped
  again at every check;
* RUN-STOP and Reset change the latch as their messages arrive, in this
  server's one event-loop thread, so they take effect in the order received,
  from one page or several: a reset never clears a RUN-STOP that came after
  it. Other commands are answered when the control thread has acted on them,
  without holding up the page's next message (a RUN-STOP never waits behind a
  Start); a motion or a Start sent before a RUN-STOP, while one was latched, or
  by a page that has since lost control, is refused, not carried out late.

State goes to every page after each control cycle and camera frames as they
are drawn; a slow page gets the newest of each, never a backlog.
"""

# (no postponed annotations: FastAPI reads the endpoints' annotations at run time)

import asyncio
import hmac
import itertools
import json
import secrets
import time
from collections import deque
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from taskcentric.errors import MissingDependencyError

from .protocol import (
    CONNECTION_DEADMAN_S,
    Hello,
    ProtocolError,
    parse_message,
    welcome,
)

WATCHDOG_PERIOD_S = 0.05  # how often the deadman looks at the controlling page [s]
# the deadman fires this long after the controller's last message, so that its motion has
# stopped within CONNECTION_DEADMAN_S (a check's period and one control cycle's wait later)
DEADMAN_FIRE_S = CONNECTION_DEADMAN_S - 0.2
RATE_PER_S = 30.0  # messages a second per connection, sustained
BURST = 60.0  # and in a burst
HELLO_TIMEOUT_S = 3.0
HEADER_TIMEOUT_S = 5.0  # a request's headers, from the connection or the last response [s]
KEEPALIVE_S = 5.0  # an idle keep-alive connection is closed after [s]
MAX_CONNECTIONS = 64  # open at once, WebSockets included; past it: 503
LOOPBACK = ("127.0.0.1", "localhost", "::1", "[::1]")


def _require_fastapi():
    try:
        import fastapi  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError as e:
        raise MissingDependencyError(e.name or "fastapi", "web") from None


@dataclass
class TokenBucket:
    """``rate`` tokens a second up to ``burst``; :meth:`take` says whether one was left."""

    rate: float = RATE_PER_S
    burst: float = BURST
    tokens: float = BURST
    stamp: float = field(default_factory=time.monotonic)

    def take(self, now: float | None = None) -> bool:
        now = time.monotonic() if now is None else now
        self.tokens = min(self.burst, self.tokens + (now - self.stamp) * self.rate)
        self.stamp = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


class Client:
    """One authenticated page: its socket, role, rate bucket and what waits to be sent."""

    def __init__(self, ws, cid: int) -> None:
        self.ws = ws
        self.id = cid
        self.role = "watch"
        self.bucket = TokenBucket()
        self.last_seen = time.monotonic()
        self.outbox: deque[str] = deque(maxlen=200)
        self.state: str | None = None
        self.pressure: str | None = None
        self.frame: bytes | None = None
        self.wake = asyncio.Event()
        self.silent = False
        self.pending: set[asyncio.Task] = set()  # answers to commands not yet acted on

    def post(self, text: str) -> None:
        self.outbox.append(text)
        self.wake.set()


class Hub:
    """The connected pages, who controls, and the fan-out of state and frames (in the
    server's event loop)."""

    def __init__(self, runner) -> None:
        self.runner = runner
        self.clients: dict[int, Client] = {}
        self.controller: int | None = None
        self.loop: asyncio.AbstractEventLoop | None = None
        self._ids = itertools.count(1)

    def new_id(self) -> int:
        return next(self._ids)

    # called from the runner's threads
    def publish_state(self, text: str) -> None:
        if self.loop is not None:
            self.loop.call_soon_threadsafe(self._fan, "state", text)

    def publish_frame(self, data: bytes) -> None:
        if self.loop is not None:
            self.loop.call_soon_threadsafe(self._fan, "frame", data)

    def publish_pressure(self, text: str) -> None:
        if self.loop is not None:
            self.loop.call_soon_threadsafe(self._fan, "pressure", text)

    def _fan(self, kind: str, payload: Any) -> None:
        for c in self.clients.values():
            setattr(c, kind, payload)
            c.wake.set()

    def roles(self) -> None:
        for c in self.clients.values():
            c.post(json.dumps({"type": "role", "role": c.role,
                               "controlled": self.controller is not None,
                               "clients": len(self.clients)}))


def _host_ok(host: str | None, allowed_hosts: tuple[str, ...] | None,
             port: int | None = None) -> bool:
    """Whether a request's ``Host`` names this server: one of ``allowed_hosts`` (None:
    any name) with ``port`` (None: any), an IPv6 address in brackets (``[::1]:8765``)."""
    if host is None:
        return False
    if allowed_hosts is None:
        return True
    host = host.lower()
    if host.startswith("["):
        name, bracket, rest = host.partition("]")
        name += bracket
    else:
        name, colon, rest = host.partition(":")
        rest = colon + rest
    digits = rest[1:]
    if rest and not (rest[0] == ":" and digits.isascii() and digits.isdigit()):
        return False  # '::1:8765' unbracketed, a second colon, a port that is not a number
    if name not in allowed_hosts:
        return False
    return port is None or int(digits or 80) == port


def _origin_ok(origin: str | None, host: str | None, allowed_hosts: tuple[str, ...] | None,
               port: int | None = None) -> bool:
    """A page's Origin must be this server (``http://`` + its Host); the Host one of
    ``allowed_hosts`` (None: any) with ``port`` (see :func:`_host_ok`)."""
    if not _host_ok(host, allowed_hosts, port):
        return False
    if origin is None:
        return True  # not a browser: the token decides
    return origin in (f"http://{host}", f"https://{host}")


def create_app(runner, token: str, *, allowed_hosts: tuple[str, ...] | None = LOOPBACK,
               port: int | None = None):
    """The FastAPI app of the page over ``runner`` (started and stopped with the app).

    Every request's ``Host`` must be one of ``allowed_hosts`` (None: any) with ``port``
    (the server's; None: any), or it gets ``421``."""
    _require_fastapi()
    from contextlib import asynccontextmanager

    from fastapi import FastAPI, WebSocket, WebSocketDisconnect
    from fastapi.responses import HTMLResponse, Response
    from fastapi.staticfiles import StaticFiles

    hub = Hub(runner)
    runner.on_state = hub.publish_state
    runner.on_frame = hub.publish_frame
    runner.on_pressure = hub.publish_pressure
    static = resources.files("taskcentric.bedside.web") / "static"

    @asynccontextmanager
    async def lifespan(app):
        hub.loop = asyncio.get_running_loop()
        runner.start()
        watchdog = asyncio.create_task(_watchdog(hub))
        try:
            yield
        finally:
            watchdog.cancel()
            await asyncio.to_thread(runner.stop)

    app = FastAPI(title="taskcentric bedside", docs_url=None, redoc_url=None,
                  openapi_url=None, lifespan=lifespan)
    app.state.hub = hub
    app.state.token = token

    headers = {
        "Content-Security-Policy": "default-src 'self'; img-src 'self' blob: data:; "
                                   "connect-src 'self'; style-src 'self'; script-src 'self'; "
                                   "frame-ancestors 'none'; base-uri 'none'; form-action 'none'",
        "X-Content-Type-Options": "nosniff", "Referrer-Policy": "no-referrer",
        "Cache-Control": "no-store",
    }

    @app.get("/", response_class=HTMLResponse)
    async def index() -> Response:
        return HTMLResponse((static / "index.html").read_text(encoding="utf-8"),
                            headers=headers)

    @app.middleware("http")
    async def host_check(request, call_next):  # against DNS rebinding: / and /static too
        hosts = request.headers.getlist("host")
        if len(hosts) != 1 or not _host_ok(hosts[0], allowed_hosts, port):
            return Response("this server answers only at the link printed by "
                            "'taskcentric bedside serve'\n", status_code=421,
                            media_type="text/plain")
        return await call_next(request)

    @app.middleware("http")
    async def security_headers(request, call_next):
        response = await call_next(request)
        for k, v in headers.items():
            response.headers.setdefault(k, v)
        return response

    app.mount("/static", StaticFiles(directory=str(static)), name="static")

    @app.websocket("/ws")
    async def ws_endpoint(ws: WebSocket) -> None:
        if not _origin_ok(ws.headers.get("origin"), ws.headers.get("host"), allowed_hosts,
                          port):
            await ws.close(code=1008, reason="origin not allowed")
            return
        await ws.accept()
        try:
            text = await asyncio.wait_for(ws.receive_text(), HELLO_TIMEOUT_S)
            hello = parse_message(text)
        except (TimeoutError, ProtocolError, KeyError, WebSocketDisconnect, RuntimeError):
            await _close(ws, 4401, "the first message must be hello with the token")
            return
        if not isinstance(hello, Hello):
            await _close(ws, 4401, "the first message must be hello with the token")
            return
        if not hmac.compare_digest(hello.token.encode(), token.encode()):
            await _close(ws, 4401, "wrong token: open the link printed by "
                                   "'taskcentric bedside serve'")
            return
        client = Client(ws, hub.new_id())
        hub.clients[client.id] = client
        if not hello.watch and hub.controller is None:
            hub.controller = client.id
            client.role = "control"
        client.post(json.dumps(welcome(client.role)))
        hub.roles()
        sender = asyncio.create_task(_sender(client))
        try:
            await _receiver(hub, client)
        except WebSocketDisconnect:
            pass
        finally:
            sender.cancel()
            hub.clients.pop(client.id, None)
            if hub.controller == client.id:
                hub.controller = None
                await asyncio.to_thread(runner.connection_lost, "the controlling page closed")
            hub.roles()

    return app


async def _close(ws, code: int, reason: str) -> None:
    try:
        await ws.send_text(json.dumps({"type": "error", "message": reason, "fatal": True}))
        await ws.close(code=code, reason=reason[:120])
    except Exception:  # noqa: BLE001 - the socket may be gone already
        pass


async def _sender(c: Client) -> None:
    try:
        while True:
            await c.wake.wait()
            c.wake.clear()
            while c.outbox:
                await c.ws.send_text(c.outbox.popleft())
            if c.state is not None:
                text, c.state = c.state, None
                await c.ws.send_text(text)
            if c.pressure is not None:
                text, c.pressure = c.pressure, None
                await c.ws.send_text(text)
            if c.frame is not None:
                data, c.frame = c.frame, None
                await c.ws.send_bytes(data)
    except Exception:  # noqa: BLE001 - the socket closed; the receiver cleans up
        return


async def _receiver(hub: Hub, c: Client) -> None:
    runner = hub.runner
    while True:
        raw = await c.ws.receive()
        if raw.get("type") == "websocket.disconnect":
            return
        c.last_seen = time.monotonic()
        c.silent = False
        text = raw.get("text")
        if text is None:
            c.post(_error("binary messages are not accepted; send JSON text"))
            continue
        try:
            m = parse_message(text)
        except ProtocolError as e:
            c.post(_error(str(e), e.msg_id))
            continue
        if m.type == "run_stop":  # never rate-limited; any page may stop the robot
            seq = runner.latch_run_stop(f"page {c.id}")  # now, in the order messages arrive
            if not runner.hold_stopped(wait=False):  # a cycle holds the lock: wait there
                await asyncio.to_thread(runner.hold_stopped)
            c.post(json.dumps({"type": "ack", "id": m.id, "of": "run_stop", "latch_seq": seq}))
            continue
        if not c.bucket.take():
            c.post(_error(f"too many messages: at most {RATE_PER_S:g} a second; this one "
                          "was not acted on", m.id))
            continue
        if m.type == "ping":
            c.post(json.dumps({"type": "pong", "t": m.t, "server_s": time.time()}))
            continue
        if m.type == "hello":
            c.post(_error("already connected", m.id))
            continue
        if m.type == "take_control":
            if hub.controller is None or hub.controller == c.id:
                hub.controller = c.id
                c.role = "control"
                hub.roles()
                c.post(json.dumps({"type": "ack", "id": m.id, "of": m.type}))
            else:
                c.post(_error("another page controls the robot; it must release control "
                              "first", m.id))
            continue
        if m.type == "release_control":
            if hub.controller == c.id:
                await asyncio.to_thread(runner.connection_lost, "control released")
                hub.controller = None
                c.role = "watch"
                hub.roles()
            c.post(json.dumps({"type": "ack", "id": m.id, "of": m.type}))
            continue
        if hub.controller != c.id:
            c.post(_error("this page only watches: take control to command the robot", m.id))
            continue
        if m.type == "reset":  # now, in the order messages arrive (never after a later stop)
            runner.reset()
            c.post(json.dumps({"type": "ack", "id": m.id, "of": m.type,
                               "latch_seq": runner.system.latch_seq}))
            continue
        # answered when the control thread has acted on it; meanwhile this page's next
        # messages are read (a RUN-STOP never waits behind a Start that waits for a cycle)
        answer = asyncio.create_task(_answer(c, m, runner.submit(m)))
        c.pending.add(answer)
        answer.add_done_callback(c.pending.discard)


async def _answer(c: Client, m: Any, fut) -> None:
    try:
        await asyncio.wrap_future(fut)
        c.post(json.dumps({"type": "ack", "id": m.id, "of": m.type}))
    except Exception as e:  # noqa: BLE001 - a refusal, with why, for the page
        c.post(_error(str(e), m.id))


def _error(message: str, msg_id: int | None = None) -> str:
    return json.dumps({"type": "error", "id": msg_id, "message": message})


async def _watchdog(hub: Hub) -> None:
    """Stop every motion when the controlling page has been silent too long, and keep it
    stopped for as long as the silence lasts: whatever would move or start while it is
    silent (a Start waiting for its lookup, a command queued before the silence) is
    stopped and dropped again at each check."""
    runner = hub.runner
    while True:
        await asyncio.sleep(WATCHDOG_PERIOD_S)
        cid = hub.controller
        c = hub.clients.get(cid) if cid is not None else None
        if c is None:
            continue
        if time.monotonic() - c.last_seen <= DEADMAN_FIRE_S:
            continue
        if c.silent and not runner.active():
            continue
        c.silent = True
        await asyncio.to_thread(runner.connection_lost,
                                f"no message from the controlling page for "
                                f"{DEADMAN_FIRE_S:g} s")


def new_token() -> str:
    """The session's secret for the page's link (128 bits): made once per server start,
    good for every page opened with the link and for their reconnections until the
    server stops (not single-use: a page reconnects with it after a network blip)."""
    return secrets.token_urlsafe(16)


def _url_host(host: str) -> str:
    """``host`` as a URL writes it: an IPv6 address in brackets (``[::1]``)."""
    host = host.strip("[]")
    return f"[{host}]" if ":" in host else host


def _uvicorn_config(app, **limits):
    """uvicorn's configuration of the page's server (``limits``: the timeouts and the
    connection cap, defaults :data:`HEADER_TIMEOUT_S`, :data:`KEEPALIVE_S`,
    :data:`MAX_CONNECTIONS`)."""
    from ._uvicorn import uvicorn_config  # imports uvicorn: only once it is needed

    limits = {"header_timeout_s": HEADER_TIMEOUT_S, "keepalive_s": KEEPALIVE_S,
              "max_connections": MAX_CONNECTIONS, **limits}
    return uvicorn_config(app, log_level="warning", access_log=False, ws_ping_interval=5.0,
                          ws_max_size=64 * 1024, lifespan="on", **limits)


def _sigterm_as_ctrl_c(signum, frame) -> None:
    raise KeyboardInterrupt


def serve(runner, *, host: str = "127.0.0.1", port: int = 8765, allow_remote: bool = False,
          token: str | None = None, print_fn=None) -> int:
    """Run the page's server until Ctrl-C or SIGTERM (either stops every motion, prints
    the "stopped" line and returns 0); prints the link (with the token) first."""
    _require_fastapi()
    import signal
    import socket
    import threading

    import uvicorn

    from taskcentric.errors import InvalidInputError

    loopback = host in LOOPBACK
    if not loopback and not allow_remote:
        raise InvalidInputError("--host", host, "127.0.0.1 or localhost (another host "
                                "needs --allow-remote: anyone who reaches it with the link "
                                "can move the robot)")
    token = token or new_token()
    if print_fn is None:
        def print_fn(text: str) -> None:
            print(text, flush=True)
    family = socket.AF_INET6 if ":" in host.strip("[]") else socket.AF_INET
    # IPPROTO_TCP, not 0: asyncio sets TCP_NODELAY only on sockets that say TCP, and
    # without it Nagle's algorithm holds small messages up to the peer's delayed ACK (40 ms)
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host.strip("[]"), port))
    except OSError as e:
        sock.close()
        raise InvalidInputError("--port", port, f"a free port on {host} ({e.strerror})") \
            from None
    sock.listen(16)
    port = sock.getsockname()[1]
    shown = "127.0.0.1" if host == "localhost" else host
    allowed = LOOPBACK if loopback else None
    checked_port = port if loopback else None
    if not loopback:
        import sys

        print(f"warning: serving on {host}: anyone on the network who has the link can move "
              "the robot and the bed; the token in the link is the only protection and the "
              "connection is not encrypted (plain http)", file=sys.stderr)
        if host.strip("[]") in ("0.0.0.0", "::"):
            shown = socket.gethostname()
    app = create_app(runner, token, allowed_hosts=allowed, port=checked_port)
    print_fn(f"http://{_url_host(shown)}:{port}/?token={token}")
    print_fn("open the link above in a browser; Ctrl-C stops the robot and the server")
    server = uvicorn.Server(_uvicorn_config(app))
    # uvicorn shuts down on SIGTERM as on Ctrl-C, then raises the signal again: SIGTERM's
    # default would end the process (143) before the "stopped" line; as Ctrl-C it does not
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _sigterm_as_ctrl_c) if main else None
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:  # uvicorn raises the Ctrl-C again once it has shut down
        pass
    finally:
        sock.close()
        if main:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
    print_fn("stopped: every motion halted, the server closed")
    return 0


class BackgroundServer:
    """The page's server in a thread of this process (tests, benchmarks, screenshots).

    ``with BackgroundServer(runner) as srv:`` starts it on a free loopback port
    (``host``: ``127.0.0.1`` or ``::1``); ``srv.url`` is the page's link with the
    token; leaving the block stops it. ``limits``: ``header_timeout_s``,
    ``keepalive_s`` [s] and ``max_connections`` instead of the server's defaults.
    """

    def __init__(self, runner, *, host: str = "127.0.0.1", token: str | None = None,
                 **limits) -> None:
        _require_fastapi()
        import socket
        import threading

        import uvicorn

        self.token = token or new_token()
        self.runner = runner
        host = host.strip("[]")
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.bind((host, 0))
        self._sock.listen(16)
        self.host, self.port = host, self._sock.getsockname()[1]
        self.app = create_app(runner, self.token, port=self.port)
        self.server = uvicorn.Server(_uvicorn_config(self.app, **limits))
        self.server.install_signal_handlers = lambda: None  # not the main thread
        self._thread = threading.Thread(target=self.server.run,
                                        kwargs={"sockets": [self._sock]}, daemon=True,
                                        name="bedside-web")

    @property
    def base(self) -> str:
        return f"http://{_url_host(self.host)}:{self.port}"

    @property
    def url(self) -> str:
        return f"{self.base}/?token={self.token}"

    @property
    def ws_url(self) -> str:
        return f"ws://{_url_host(self.host)}:{self.port}/ws"

    def __enter__(self) -> "BackgroundServer":
        self._thread.start()
        deadline = time.monotonic() + 30.0
        while not self.server.started:
            if time.monotonic() > deadline or not self._thread.is_alive():
                raise RuntimeError("the page's server did not start")
            time.sleep(0.02)
        return self

    def __exit__(self, *exc: object) -> None:
        self.server.should_exit = True
        self._thread.join(timeout=15.0)
        self._sock.close()
