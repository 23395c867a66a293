"""A headless viser tab that reads its GUI off the wire: it decodes what the server sends, keeps
the GUI components (label, value, markdown content) as the page would, and sends the messages a
browser sends when a user clicks a button or types a value.

It times what the server makes a user wait for, without a renderer: from the moment an edit
leaves the "browser" until the window of messages holding the answer has arrived. The load check
(``benchmarks/bench_app_load.py``) uses it for six users at once, whose six browsers would each
render on their own machine, not on the server's cores. Two ends are timed (:meth:`WireClient.
answer`): the answer shown here (read, decoded and applied by this process's threads), and the
answer on this client's socket (the kernel's receive stamp, :mod:`~ambit_lab.viz.socket_stamps`),
which leaves out this process's own wait for a core and its interpreter.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import msgspec
import zstandard

from ambit_lab.viz import socket_stamps
from ambit_lab.viz.headless_client import HeadlessClient

log = logging.getLogger(__name__)

_HEADER = 16  # [bytes] decompressed and compressed sizes, little-endian uint64 each
STAMPS_KEPT = 64  # windows whose send and arrival times a client keeps


def decode_window(raw: bytes) -> list[dict[str, Any]]:
    """The messages of one window as viser's server sends them (16-byte header, zstd-compressed
    msgpack, then raw binary buffers, which are left out: arrays stay placeholders)."""
    return decode_stamped_window(raw)[0]


def decode_stamped_window(raw: bytes) -> tuple[list[dict[str, Any]], float]:
    """:func:`decode_window`, and the server's ``time.perf_counter()`` when it encoded the
    window [s] (viser stamps each; one clock with this machine's processes on Linux)."""
    if len(raw) < _HEADER:
        raise ValueError(f"a viser window has a {_HEADER}-byte header; got {len(raw)} bytes")
    n_inner = int.from_bytes(raw[:8], "little")
    n_comp = int.from_bytes(raw[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(
        raw[_HEADER : _HEADER + n_comp], max_output_size=n_inner
    )
    window = msgspec.msgpack.decode(inner)
    return list(window["messages"]), float(window["timestampSec"])


def plain(markdown: str) -> str:
    """Markdown as a page shows its text: emphasis and code marks dropped, hard line breaks
    (two spaces, newline) as newlines (enough for the workbench's status lines)."""
    return markdown.replace("  \n", "\n").replace("**", "").replace("__", "").replace("`", "")


@dataclass(frozen=True)
class Answer:
    """One timed answer [ms].

    Attributes:
        shown_ms: from the edit's action (finding the component, showing the edit, sending it)
            until the answer shows here (its window received, decoded and applied, stamped
            by the thread that read it: a page shows what its own thread decoded).
        on_socket_ms: from the edit's send until the window that showed the answer was on this
            client's socket (the kernel's stamp); ``None`` where the kernel gives no stamps.
    """

    shown_ms: float
    on_socket_ms: float | None


@dataclass
class _Watch:
    """A text awaited, and the first window that showed it: when it was on the socket, and when
    it had been applied here (by the thread that read it, as a page shows what its own thread
    decoded; the waiting thread's wake-up after it is the script's, not the page's) [s]."""

    text: str
    on_socket_at: float | None = None
    shown_at: float | None = None
    hit: bool = False


class WireClient(HeadlessClient):
    """One tab on a viser server at ``host:port`` that keeps the server's GUI as data.

    Attributes:
        components: uuid -> the component's creation message (``type``, ``value``, ``props``
            with ``label``, or ``_markdown`` for a markdown), kept current by the server's
            updates.
        windows: windows received so far.
        stamps: for each window received, (when the server encoded it, when it was on this
            client's socket or ``None``, when it was decoded here) [s, ``time.perf_counter``];
            kept for the last :data:`STAMPS_KEPT` windows.
        sent_at: when the last edit was handed to the socket [s, ``time.perf_counter``].
    """

    ws: socket_stamps.StampedConnection

    def __init__(self, port: int, host: str = "127.0.0.1") -> None:
        self.components: dict[str, dict[str, Any]] = {}
        self.windows = 0
        self.stamps: collections.deque[tuple[float, float | None, float]] = collections.deque(
            maxlen=STAMPS_KEPT
        )
        self.sent_at = 0.0
        self._cv = threading.Condition()
        self._watch: _Watch | None = None
        super().__init__(port, host)

    def _connect(self, host: str, port: int) -> socket_stamps.StampedConnection:
        return socket_stamps.connect(host, port, self._window, **self.WS_OPTIONS)

    def __repr__(self) -> str:
        return f"WireClient(components={len(self.components)}, windows={self.windows})"

    def _window(self, raw: bytes, on_socket: float | None) -> None:
        """One window from the server, on the socket at ``on_socket`` [s], in the thread that
        read it: decoded and applied (a window that cannot be decoded is dropped, logged)."""
        try:
            messages, sent_at = decode_stamped_window(raw)
        except (ValueError, zstandard.ZstdError, msgspec.DecodeError):
            log.exception("a window from the server could not be decoded")
            return
        self.stamps.append((sent_at, on_socket, time.perf_counter()))  # before waiters wake
        with self._cv:  # (reentrant) the waiters wake once both are done
            self._apply(messages)
            self._answered(on_socket)
        self.windows += 1

    def _drain(self) -> None:
        """A message in more than one frame is read here (a text one dropped); the windows
        viser sends, one frame each, reach :meth:`_window` from the socket's reading thread."""
        try:
            while True:
                raw = self.ws.recv()
                on_socket = self.ws.arrivals.popleft()  # (stamped before recv() returned it)
                if isinstance(raw, bytes):
                    self._window(raw, on_socket)
        except Exception:  # the connection closed
            with self._cv:
                self._cv.notify_all()

    def _apply(self, messages: list[dict[str, Any]]) -> None:
        with self._cv:
            for m in messages:
                kind = m.get("type", "")
                if kind == "GuiUpdateMessage" and m["uuid"] in self.components:
                    c = self.components[m["uuid"]]
                    for k, v in m["updates"].items():
                        (c if k == "value" else c.setdefault("props", {}))[k] = v
                elif kind == "GuiRemoveMessage":
                    self.components.pop(m["uuid"], None)
                elif kind.startswith("Gui") and "container_uuid" in m and "uuid" in m:
                    self.components[m["uuid"]] = m
            self._cv.notify_all()

    def _answered(self, on_socket: float | None) -> None:
        """After a window from the server (on the socket at ``on_socket`` [s]), under the
        lock: the awaited text's window is the first that shows it."""
        w = self._watch
        if w is not None and not w.hit and w.text in self._text():
            w.hit, w.on_socket_at, w.shown_at = True, on_socket, time.perf_counter()

    # -- reading the GUI ----------------------------------------------------------------------
    def text(self) -> str:
        """Every shown markdown's content (visible, in visible folders) as text (:func:`plain`),
        in arrival order."""
        with self._cv:
            return self._text()

    def _text(self) -> str:
        return "\n".join(
            plain(str(c["props"].get("_markdown", "")))  # viser sends it as "_markdown"
            for c in self.components.values()
            if c["type"] == "GuiMarkdownMessage" and self._shown(c)
        )

    def _shown(self, c: dict[str, Any]) -> bool:
        """The component is visible, and so is every folder it is in (as the page shows it)."""
        while c.get("props", {}).get("visible", True):
            parent = self.components.get(c.get("container_uuid", ""))
            if parent is None:
                return True
            c = parent
        return False

    def find(self, label: str, kind: str = "GuiButtonMessage", timeout_s: float = 0.0) -> str:
        """The uuid of the first shown component (visible, in visible folders) of message type
        ``kind`` labelled ``label``, waiting up to ``timeout_s`` for it to arrive.

        Raises:
            KeyError: no such component; the message lists the labels there are.
        """

        def match() -> str | None:
            for uuid, c in self.components.items():
                p = c.get("props", {})
                if c["type"] == kind and p.get("label") == label and self._shown(c):
                    return uuid
            return None

        with self._cv:
            self._cv.wait_for(lambda: match() is not None, timeout_s)
            if (uuid := match()) is not None:
                return uuid
            labels = sorted(
                str(c.get("props", {}).get("label"))
                for c in self.components.values()
                if c["type"] == kind
            )
        raise KeyError(f"no visible {kind} labelled {label!r}; there are: {labels}")

    def value(self, uuid: str) -> Any:
        """A component's current value."""
        with self._cv:
            return self.components[uuid].get("value")

    # -- acting as the user -------------------------------------------------------------------
    def send_update(self, uuid: str, **updates: Any) -> None:
        """Send what the browser sends when the user changes a component (``value=True``: a
        click), and show the change here as the page does."""
        msg = {"type": "GuiUpdateMessage", "uuid": uuid, "updates": updates}
        self._apply([msg])  # the page shows its own edit (the server does not echo it back)
        data = msgspec.msgpack.encode(msg)
        self.sent_at = time.perf_counter()
        self.ws.send(data)

    def click(self, label: str) -> None:
        """Click the visible button labelled ``label``."""
        self.send_update(self.find(label), value=True)

    def wait_for_text(self, text: str, timeout_s: float = 60.0) -> float:
        """Wait until a markdown shows ``text``; the time it arrived [s, ``perf_counter``].

        Raises:
            TimeoutError: it did not arrive within ``timeout_s``; the message quotes the GUI.
        """
        with self._cv:
            if not self._cv.wait_for(lambda: text in self._text(), timeout_s):
                shown = self._text()[-600:]
                raise TimeoutError(
                    f"the tab never showed {text!r} in {timeout_s} s; it shows: {shown!r}"
                )
            return time.perf_counter()

    def time_answer(self, act: Callable[[], None], text: str, timeout_s: float = 60.0) -> float:
        """Milliseconds from ``act()`` (which sends the user's edit) until a markdown shows
        ``text`` (the window holding it received and decoded)."""
        return self.answer(act, text, timeout_s).shown_ms

    def answer(self, act: Callable[[], None], text: str, timeout_s: float = 60.0) -> Answer:
        """Time ``act()`` (which sends one edit) until a markdown shows ``text``: until it shows
        here, and until the window that showed it was on this client's socket (:class:`Answer`).

        Raises:
            ValueError: ``text`` shows already (the answer could not be told from what was
                there).
            TimeoutError: it did not show within ``timeout_s``.
        """
        with self._cv:
            if text in self._text():
                raise ValueError(f"the tab shows {text!r} already: no answer can be timed by it")
            self._watch = watch = _Watch(text)
        try:
            t0 = time.perf_counter()
            act()
            shown = self.wait_for_text(text, timeout_s)
        finally:
            with self._cv:
                self._watch = None
        at = watch.on_socket_at
        shown = shown if watch.shown_at is None else watch.shown_at  # (None: shown by act())
        return Answer(1e3 * (shown - t0), None if at is None else 1e3 * (at - self.sent_at))


__all__ = [
    "STAMPS_KEPT",
    "Answer",
    "WireClient",
    "decode_stamped_window",
    "decode_window",
    "plain",
]
