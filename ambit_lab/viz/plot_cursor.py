"""Plotly panels with a moving time cursor (:class:`CursorPlot`), and the throttle that moves
the cursors of a tab's plots during playback (:class:`TimeCursor`).

viser 1.1's plotly panel takes a whole figure at a time (no partial update, no click events),
so a cursor move re-sends the figure and the page runs ``Plotly.react`` on all of it:

- the server serialises the figure's data once (:meth:`CursorPlot.show`); a cursor move
  re-serialises only the layout and splices the two (under a millisecond);
- the layout carries ``datarevision``, unchanged by a cursor move, so ``Plotly.react`` does
  not diff the data arrays; a figure whose data changed gets a new revision (the caller's, or
  a counter). The page's cost is still about proportional to the number of traces
  (``benchmarks/bench_plot_cursor.py``), which is why the workbench throttles the moves during
  playback (:class:`TimeCursor`) and merges the coordinate plot's lines into few traces.

The cursor is one vertical line per subplot (``xref`` the subplot's x axis, ``yref`` its y
axis' domain), at the playback time.
"""

from __future__ import annotations

import json
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import msgspec
import plotly.graph_objects as go
import viser
from plotly.subplots import make_subplots

CURSOR_LINE = {"color": "rgba(20,20,20,0.75)", "width": 1.5}
CURSOR_PERIOD_S = 0.25  # during playback the cursors move at most every 0.25 s (4 Hz) by default
_XAXIS = re.compile(r"^xaxis(\d*)$")


def _numpy_to_list(obj: Any) -> Any:
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"a plotly figure holds a {type(obj).__name__}, which is not JSON")


#: JSON of a figure's parts as bytes: msgspec's encoder, about 6 times faster than ``json.dumps``
#: on the coordinate plot (72 kB: 0.6 ms against 3.6 ms), time that holds the GIL, and every
#: tab's edit re-sends that figure. NaN goes out as ``null`` (what Plotly draws as a gap); numpy
#: scalars and arrays as their ``tolist()``, as ``json.dumps`` would not.
_ENCODE = msgspec.json.Encoder(enc_hook=_numpy_to_list).encode


def figure_dict(fig: go.Figure) -> dict[str, Any]:
    """A figure as plotly JSON (``data``, ``layout``), its arrays left as numpy (the encoder
    lists them), without ``to_json``'s deep copy, base64 pass and round trip through a string:
    on the workbench's execution figure 31 ms against about 1, time that holds the GIL. It
    shares the figure's own dicts: build a new figure rather than change one after."""
    return {"data": list(fig._data), "layout": fig._layout}


@lru_cache(maxsize=16)
def _subplot_layout(rows: int, cols: int, titles: tuple[str, ...], v_gap: float) -> str:
    fig = make_subplots(
        rows=rows,
        cols=cols,
        shared_xaxes=True,
        subplot_titles=titles,
        vertical_spacing=v_gap,
        horizontal_spacing=0.13 if cols > 1 else 0.0,
    )
    return json.dumps(json.loads(fig.to_json())["layout"])


def subplot_layout(
    rows: int, cols: int, titles: tuple[str, ...], v_gap: float = 0.07
) -> dict[str, Any]:
    """A plotly layout (JSON dict) of a grid of subplots sharing their x axes, titled; built by
    ``make_subplots`` once per shape (it costs about 80 ms), a fresh copy each call."""
    return json.loads(_subplot_layout(rows, cols, titles, v_gap))


def axis_suffix(i: int) -> str:
    """The axis-name suffix of the i-th subplot (0-based, row-major): ``""``, ``"2"``, ..."""
    return "" if i == 0 else str(i + 1)


def cursor_shapes(layout: dict[str, Any], t_s: float) -> list[dict[str, Any]]:
    """One vertical line at ``t_s`` per x axis of a plotly layout (a figure without axes
    entries has the one default axis)."""
    axes = sorted((m.group(1) for k in layout if (m := _XAXIS.match(k))), key=lambda s: int(s or 1))
    shapes = []
    for suffix in axes or [""]:
        anchor = layout.get(f"xaxis{suffix}", {}).get("anchor", f"y{suffix}")
        shapes.append(
            {
                "type": "line",
                "name": "cursor",
                "xref": f"x{suffix}",
                "yref": f"{anchor} domain",
                "x0": t_s,
                "x1": t_s,
                "y0": 0.0,
                "y1": 1.0,
                "line": CURSOR_LINE,
            }
        )
    return shapes


@dataclass
class CursorStats:
    """What a :class:`CursorPlot` has sent.

    Attributes:
        figures: full figures sent (new data or styles).
        cursor_moves: cursor-only updates sent.
        cursor_ms: server-side time of the last cursor update (build + queue) [ms].
        figure_ms: server-side time of the last full figure (serialise + queue) [ms].
        message_bytes: size of the last message's JSON [bytes].
    """

    figures: int = 0
    cursor_moves: int = 0
    cursor_ms: float = 0.0
    figure_ms: float = 0.0
    message_bytes: int = 0


class CursorPlot:
    """A viser plotly panel showing one figure and a vertical time cursor.

    Thread-safe: :meth:`show` and :meth:`set_cursor` may come from different threads.

    Args:
        handle: the panel (``gui.add_plotly``).
    """

    def __init__(self, handle: viser.GuiPlotlyHandle) -> None:
        self.handle = handle
        self.stats = CursorStats()
        self._lock = threading.Lock()
        self._data_json = "[]"
        self._layout: dict[str, Any] = {}
        self._cursor_t: float | None = None
        self._revision = 0

    def __repr__(self) -> str:
        return f"CursorPlot(cursor={self._cursor_t}, figures={self.stats.figures})"

    @property
    def cursor_s(self) -> float | None:
        """The cursor's time [s] (None: no cursor)."""
        return self._cursor_t

    @property
    def figure(self) -> dict[str, Any]:
        """The figure as sent (plotly JSON: ``data``, ``layout`` with the cursor shapes)."""
        with self._lock:
            return json.loads(self._message())

    def show(self, figure: go.Figure | dict[str, Any]) -> None:
        """Show a figure (a plotly figure or its JSON dict), with the current cursor. A dict
        whose layout has a ``datarevision`` keeps it (the same revision: the same data arrays);
        otherwise the figure gets a new revision."""
        t0 = time.perf_counter()
        d = figure_dict(figure) if isinstance(figure, go.Figure) else figure
        layout = dict(d.get("layout", {}))
        with self._lock:
            if "datarevision" not in layout:
                self._revision += 1
                layout["datarevision"] = f"r{self._revision}"
            self._data_json = _ENCODE(d.get("data", [])).decode()
            self._layout = layout
            self._send()
            self.stats.figures += 1
            self.stats.figure_ms = 1e3 * (time.perf_counter() - t0)

    def set_cursor(self, t_s: float | None) -> None:
        """Move the cursor to ``t_s`` [s] (None: remove it); re-sends the layout only."""
        t0 = time.perf_counter()
        with self._lock:
            t = None if t_s is None else round(float(t_s), 3)
            if t == self._cursor_t:
                return
            self._cursor_t = t
            self._send()
            self.stats.cursor_moves += 1
            self.stats.cursor_ms = 1e3 * (time.perf_counter() - t0)

    def _message(self) -> str:
        layout = dict(self._layout)
        if self._cursor_t is not None:
            shapes = [*layout.get("shapes", []), *cursor_shapes(layout, self._cursor_t)]
            layout["shapes"] = shapes
        return f'{{"data":{self._data_json},"layout":{_ENCODE(layout).decode()}}}'

    def _send(self) -> None:
        # what viser's own ``figure`` setter does after ``figure.to_json()``: assign the JSON
        # prop, which queues the update (the setter would re-serialise the data every time)
        message = self._message()
        self.stats.message_bytes = len(message)
        self.handle._plotly_json_str = message


class TimeCursor:
    """Moves the cursors of several plots to the playback time: at once when paused or
    seeking, at most every ``period_s`` during playback (a cursor move re-sends a figure).

    The moves run on ``submit`` (a keyed worker's ``submit``: the latest pending move wins).

    Args:
        plots: the plots whose cursors move.
        submit: ``submit(key, fn)`` of the worker that sends.
        period_s: the playback throttle [s].
    """

    def __init__(
        self,
        plots: list[CursorPlot],
        submit: Callable[[str, Callable[[], None]], None],
        period_s: float = CURSOR_PERIOD_S,
    ) -> None:
        self.plots = list(plots)
        self.submit = submit
        self.period_s = period_s
        self._last_s = -float("inf")
        self.t_s: float | None = None  # the time last sent [s]

    def __repr__(self) -> str:
        return f"TimeCursor(plots={len(self.plots)}, period_s={self.period_s}, t_s={self.t_s})"

    def follow(self, plots: list[CursorPlot]) -> list[CursorPlot]:
        """Move the cursors of ``plots`` from now on (the others keep theirs); returns the
        plots followed until now."""
        old, self.plots = self.plots, list(plots)
        return old

    def update(self, t_s: float, playing: bool) -> None:
        """The playback time is ``t_s`` [s]; ``playing``: the clock runs (throttled)."""
        now = time.monotonic()
        if playing and now - self._last_s < self.period_s:
            return
        self._last_s = now
        self.t_s = t_s
        plots = list(self.plots)

        def move() -> None:
            for plot in plots:
                plot.set_cursor(t_s)

        self.submit("cursor", move)


__all__ = [
    "CURSOR_PERIOD_S",
    "CursorPlot",
    "CursorStats",
    "TimeCursor",
    "axis_suffix",
    "cursor_shapes",
    "subplot_layout",
]
