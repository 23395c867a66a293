"""A headless viser client: a real websocket connection that counts as a browser tab.

viser registers a client once it reports its camera; this client sends one camera message and
then reads and drops whatever the server sends. Tests and benchmarks use it to drive per-tab
sessions (``server.on_client_connect``) without a browser.
"""

from __future__ import annotations

import threading
from typing import ClassVar

import msgspec
import viser
from viser._messages import ViewerCameraMessage
from websockets.sync.client import ClientConnection, connect


class HeadlessClient:
    """Connect to a viser server on ``host:port`` as one tab (close it with :meth:`close`)."""

    #: what viser's page asks of its websocket: viser's subprotocol, no limit on a message's size
    WS_OPTIONS: ClassVar[dict[str, object]] = {
        "subprotocols": [f"viser-v{viser.__version__}"],
        "max_size": None,
    }

    def __init__(self, port: int, host: str = "127.0.0.1") -> None:
        self.ws = self._connect(host, port)
        camera = ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0),
            position=(1.5, -1.5, 1.2),
            fov=1.0,
            near=0.01,
            far=100.0,
            image_height=720,
            image_width=1280,
            look_at=(0.0, 0.0, 0.6),
            up_direction=(0.0, 0.0, 1.0),
        )
        self.ws.send(msgspec.msgpack.encode(camera.as_serializable_dict()))
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()

    def _connect(self, host: str, port: int) -> ClientConnection:
        """The websocket to the server (viser's subprotocol, no size limit)."""
        return connect(f"ws://{host}:{port}", **self.WS_OPTIONS)  # type: ignore[arg-type]

    def _drain(self) -> None:
        try:
            while True:
                self.ws.recv()
        except Exception:  # the connection closed
            return

    def close(self) -> None:
        """Close the connection (the server then drops the tab's session)."""
        self.ws.close()


__all__ = ["HeadlessClient"]
