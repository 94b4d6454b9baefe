"""uvicorn as the page's server runs it: the connection limits uvicorn lacks.

uvicorn (h11) closes a keep-alive connection ``timeout_keep_alive`` after its
last response, but never one that has not finished a request's headers: a
connection that sends nothing, or its headers a byte at a time (slowloris), is
held for ever, and a byte received cancels the keep-alive timer. So
:func:`uvicorn_config` runs uvicorn with its own HTTP protocol
(:class:`_GuardedH11Protocol`):

* a request's headers must be complete within ``header_timeout_s`` of the
  connection's opening or of the previous response (the rest of an unread
  body included), or the connection is closed;
* past ``max_connections`` open connections (WebSockets included) a new one
  gets ``503`` and is closed at once.

An invalid UTF-8 text frame is closed with 1007 by uvicorn, which also logs a
traceback; :class:`_OneLineWebSocketProtocol` logs it in one line instead.
This module imports uvicorn (the ``web`` extra): import it only where that
is already needed.
"""

from __future__ import annotations

import asyncio
from typing import Any

import uvicorn
from uvicorn.protocols.http.h11_impl import H11Protocol

_BUSY = (b"HTTP/1.1 503 Service Unavailable\r\ncontent-type: text/plain; charset=utf-8\r\n"
         b"connection: close\r\ncontent-length: 36\r\n\r\ntoo many connections: try again soon")


class _GuardedH11Protocol(H11Protocol):
    """uvicorn's h11 protocol with a deadline for each request's headers and a cap on
    open connections (the class attributes; :func:`uvicorn_config` sets them)."""

    header_timeout_s: float = 5.0
    max_connections: int = 64

    _header_timer: asyncio.TimerHandle | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        super().connection_made(transport)  # type: ignore[arg-type]
        if len(self.connections) > self.max_connections:
            self.logger.warning("refused a connection: %d open, at most %d",
                                len(self.connections) - 1, self.max_connections)
            self.transport.write(_BUSY)
            self.transport.close()
            return
        self._arm()

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)

    def handle_events(self) -> None:
        cycle = self.cycle
        super().handle_events()
        # a new request's headers are complete (a new cycle), or the connection became a
        # WebSocket (which has its own deadline: the hello's)
        if self.cycle is not cycle or self.transport.get_protocol() is not self:
            self._disarm()

    def on_response_complete(self) -> None:
        if not self.transport.is_closing():
            self._arm()  # before uvicorn's own handling: a pipelined request disarms it
        super().on_response_complete()

    def _arm(self) -> None:
        self._disarm()
        self._header_timer = self.loop.call_later(self.header_timeout_s, self._too_slow)

    def _disarm(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def _too_slow(self) -> None:
        self._header_timer = None
        if not self.transport.is_closing():
            self.transport.close()


_OneLineWebSocketProtocol: type[asyncio.Protocol] | None
try:
    from uvicorn.protocols.websockets.websockets_sansio_impl import (
        WebSocketsSansIOProtocol,
    )
except ImportError:  # an older uvicorn: its own WebSocket protocol
    _OneLineWebSocketProtocol = None
else:
    class _OneLineWebSocketProtocol(WebSocketsSansIOProtocol):  # type: ignore[no-redef]
        """uvicorn's WebSocket protocol, logging an invalid UTF-8 text frame in one line."""

        def send_receive_event_to_app(self) -> None:
            if self.curr_msg_data_type == "text" and not self.close_sent:
                try:
                    b"".join(self.frames).decode()
                except UnicodeDecodeError as e:
                    self.frames = []
                    peer = f"{self.client[0]}:{self.client[1]}" if self.client else "a client"
                    self.logger.warning("WebSocket from %s closed with 1007: a text "
                                        "message is not UTF-8 (at byte %d)", peer, e.start)
                    self.conn.send_close(1007, "invalid UTF-8")
                    self.handle_parser_exception()
                    return
            super().send_receive_event_to_app()


def uvicorn_config(app: Any, *, header_timeout_s: float, keepalive_s: float,
                   max_connections: int, **kw: Any) -> uvicorn.Config:
    """uvicorn's configuration for ``app`` with the limits above (``kw``: more of
    :class:`uvicorn.Config`'s options)."""
    http = type("GuardedH11Protocol", (_GuardedH11Protocol,),
                {"header_timeout_s": header_timeout_s, "max_connections": max_connections})
    if _OneLineWebSocketProtocol is not None:
        kw.setdefault("ws", _OneLineWebSocketProtocol)
    return uvicorn.Config(app, http=http, timeout_keep_alive=keepalive_s, **kw)  # type: ignore[arg-type]
