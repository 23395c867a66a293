"""When each websocket message reached the client's socket: the kernel's receive stamp.

A client's own process reads a message some time after it arrived: its threads have to be woken
and given a core and the interpreter. When the client stands in for a browser on another machine
(the load check's users share this machine's cores with the server), that wait is the test
rig's, not the server's. Linux stamps each packet as it is received (``SO_TIMESTAMPNS``; on the
loopback, as the server's send hands it over), and :func:`connect` keeps, for each message, the
stamp of the read that completed it, on ``time.perf_counter``'s clock.

Written here because neither ``websockets`` nor the standard library reads the stamps: a socket
whose ``recv`` is a ``recvmsg`` with room for them, and a connection that pairs each message
with the stamp of the read that completed it.
"""

from __future__ import annotations

import collections
import functools
import socket
import struct
import sys
import time
from collections.abc import Callable
from typing import Any

from websockets.frames import Frame, Opcode
from websockets.sync.client import ClientConnection
from websockets.sync.client import connect as ws_connect

#: Linux's ``SO_TIMESTAMPNS`` (its old name, a ``timespec`` of two longs; not in :mod:`socket`)
SO_TIMESTAMPNS = 35
_TIMESPEC = struct.Struct("@ll")
_ANCILLARY = socket.CMSG_SPACE(_TIMESPEC.size)
_DATA = (Opcode.TEXT, Opcode.BINARY, Opcode.CONT)


def realtime_to_perf_counter_s(stamp_ns: int) -> float:
    """A ``CLOCK_REALTIME`` stamp [ns] on ``time.perf_counter``'s clock [s] (the offset taken
    now: the two clocks drift apart by microseconds an hour)."""
    offset_ns = time.clock_gettime_ns(time.CLOCK_REALTIME) - time.perf_counter_ns()
    return (stamp_ns - offset_ns) * 1e-9


class StampedSocket(socket.socket):
    """A TCP socket whose ``recv`` keeps the kernel's receive stamp of what it read
    (``received_at`` [s, ``time.perf_counter``]; ``None`` until a read carries one)."""

    received_at: float | None = None

    def enable_stamps(self) -> bool:
        """Ask the kernel to stamp received data; whether it can (Linux) [bool]."""
        if not sys.platform.startswith("linux"):
            return False
        self.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        return True

    def recv(self, bufsize: int, flags: int = 0) -> bytes:
        data, ancillary, _, _ = self.recvmsg(bufsize, _ANCILLARY, flags)
        for level, kind, raw in ancillary:
            if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS:
                sec, nsec = _TIMESPEC.unpack(raw[: _TIMESPEC.size])
                self.received_at = realtime_to_perf_counter_s(sec * 1_000_000_000 + nsec)
        return data


#: ``on_message(data, on_socket_at)``: a whole binary message and its stamp [s] (or None)
OnMessage = Callable[[bytes, "float | None"], None]


class StampedConnection(ClientConnection):
    """A client connection that keeps, for each message received, the kernel's stamp of the
    read that completed it (``arrivals``, in the order :meth:`recv` returns the messages; pop
    one per message).

    With ``on_message``, each binary message that comes in one frame (as viser sends its
    windows) is handed to it by the thread that read it, with its stamp, instead of being
    queued for :meth:`recv` (one thread fewer to wake before it is seen, as in a page, whose
    one thread reads and shows); the others are queued as before."""

    def __init__(self, *args: Any, on_message: OnMessage | None = None, **kwargs: Any) -> None:
        self.arrivals: collections.deque[float | None] = collections.deque()
        self.on_message = on_message
        super().__init__(*args, **kwargs)

    def process_event(self, event: Any) -> None:
        if isinstance(event, Frame) and event.opcode in _DATA and event.fin:
            at = getattr(self.socket, "received_at", None)  # (before it is read)
            if self.on_message is not None and event.opcode is Opcode.BINARY:
                self.on_message(bytes(event.data), at)  # a whole message in one frame
                return
            self.arrivals.append(at)
        super().process_event(event)


def connect(
    host: str, port: int, on_message: OnMessage | None = None, **kwargs: Any
) -> StampedConnection:
    """A websocket to ``ws://host:port`` whose messages carry their arrival on this socket
    (:class:`StampedConnection`, ``on_message`` set before the first message can arrive; the
    stamps are ``None`` where the kernel gives none)."""
    sock = StampedSocket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.enable_stamps()
        sock.connect((host, port))
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    except OSError:
        sock.close()
        raise
    make = functools.partial(StampedConnection, on_message=on_message)
    ws = ws_connect(f"ws://{host}:{port}", sock=sock, create_connection=make, **kwargs)  # type: ignore[arg-type]
    assert isinstance(ws, StampedConnection)
    return ws


__all__ = [
    "SO_TIMESTAMPNS",
    "OnMessage",
    "StampedConnection",
    "StampedSocket",
    "connect",
    "realtime_to_perf_counter_s",
]
