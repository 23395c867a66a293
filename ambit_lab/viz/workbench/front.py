"""The workbench's front door (:class:`FrontDoor`): one address for every user, each browser
tab served by a process of its own (:mod:`~ambit_lab.viz.workbench.tab_processes`).

The door serves viser's client page itself and relays each websocket that the page opens to a
tab process taken for it, message for message in both directions, until either side closes;
the tab process then exits. The user sees one port (an SSH forward of that port is all a remote
user needs), the tabs share the data on disk, and no tab's work shares an interpreter with
another's. The relay is the door's only work: a few tens of microseconds per message, on one
asyncio loop in a thread of its own.
"""

from __future__ import annotations

import asyncio
import gzip
import http
import threading
from pathlib import Path
from typing import Any

import viser
import websockets
from websockets.asyncio.client import connect
from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.http11 import Request, Response
from websockets.typing import Subprotocol

from ambit_lab.viz.workbench.tab_processes import TabProcess, TabProcesses

CLIENT_PAGE = Path(viser.__file__).parent / "client" / "build" / "index.html"
MAX_MESSAGE_BYTES = 50 * 1024 * 1024  # as viser's own server


class FrontDoor:
    """Serve ``processes``' tabs at http://HOST:PORT (``port=0``: a free one, see :attr:`port`).

    Raises:
        OSError: HOST:PORT cannot be listened on (the processes are closed).

    Attributes:
        port: the port the door listens on.
        relays: the tab process of each open connection (by the connection's id).
    """

    def __init__(self, processes: TabProcesses, host: str = "127.0.0.1", port: int = 0) -> None:
        self.processes = processes
        self.host = host
        self.relays: dict[int, TabProcess] = {}
        self._page = CLIENT_PAGE.read_bytes()
        self._page_gz = gzip.compress(self._page)
        self._loop = asyncio.new_event_loop()
        self._stop: asyncio.Event | None = None
        self._error: OSError | None = None
        ready = threading.Event()
        self._thread = threading.Thread(
            target=self._run, args=(port, ready), daemon=True, name="ambit-front-door"
        )
        self._thread.start()
        if not ready.wait(30.0):
            raise RuntimeError(f"the front door did not start listening on {host}:{port}")
        if self._error is not None:
            processes.close()
            raise OSError(
                f"the workbench cannot listen on {host}:{port} ({self._error}): "
                "is another server on that port? Choose another with --port"
            ) from self._error
        self.port: int = self._port

    def __repr__(self) -> str:
        return f"FrontDoor({self.host}:{self.port}, relays={len(self.relays)})"

    def _run(self, port: int, ready: threading.Event) -> None:
        asyncio.set_event_loop(self._loop)

        async def main() -> None:
            self._stop = asyncio.Event()
            async with serve(
                self._relay,
                self.host,
                port,
                max_size=MAX_MESSAGE_BYTES,
                compression=None,
                process_request=self._http,
                select_subprotocol=lambda _, offered: next(
                    (Subprotocol(p) for p in offered if p.startswith("viser-v")), None
                ),
            ) as server:
                self._port = server.sockets[0].getsockname()[1]
                ready.set()
                await self._stop.wait()

        try:
            self._loop.run_until_complete(main())
        except OSError as err:  # the port is taken, the host is not ours
            self._error = err
            ready.set()

    def _http(self, _conn: ServerConnection, request: Request) -> Response | None:
        """The client page for a plain GET (any path: the page is one file), None for the
        websocket handshake."""
        if request.headers.get("Upgrade", "").lower() == "websocket":
            return None
        gz = "gzip" in request.headers.get("Accept-Encoding", "")
        body = self._page_gz if gz else self._page
        headers = Headers(
            {
                "Content-Type": "text/html; charset=utf-8",
                "Content-Length": str(len(body)),
                "Content-Encoding": "gzip" if gz else "identity",
            }
        )
        return Response(http.HTTPStatus.OK, "OK", headers, body)

    async def _relay(self, down: ServerConnection) -> None:
        """One browser tab: take a tab process, relay both ways until one side closes."""
        proc = await asyncio.get_running_loop().run_in_executor(None, self.processes.take)
        self.relays[id(down)] = proc
        protocols = [down.subprotocol] if down.subprotocol else None
        try:
            async with connect(
                f"ws://127.0.0.1:{proc.port}",
                subprotocols=protocols,
                max_size=MAX_MESSAGE_BYTES,
                compression=None,
                open_timeout=60.0,
            ) as up:
                pumps = [asyncio.create_task(_pump(a, b)) for a, b in ((down, up), (up, down))]
                _, pending = await asyncio.wait(pumps, return_when=asyncio.FIRST_COMPLETED)
                for t in pending:
                    t.cancel()
        finally:
            self.relays.pop(id(down), None)
            await asyncio.get_running_loop().run_in_executor(None, self.processes.release, proc)

    def close(self) -> None:
        """Stop listening, then stop every tab process."""
        if self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(10.0)
        self.processes.close()


async def _pump(src: Any, dst: Any) -> None:
    """Every message of ``src`` to ``dst``, until ``src`` closes."""
    try:
        async for msg in src:
            await dst.send(msg)
    except websockets.ConnectionClosed:
        pass


__all__ = ["CLIENT_PAGE", "FrontDoor"]
