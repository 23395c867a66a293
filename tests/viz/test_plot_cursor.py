"""Plots with a time cursor on a real viser server: a cursor move re-sends the layout with one
line per subplot and keeps the data and its revision; new data gets a new revision; during
playback the cursors move at most every period, exactly when paused."""

from __future__ import annotations

import base64
import json
import time
from collections.abc import Callable, Iterator

import numpy as np
import plotly.graph_objects as go
import pytest
import viser
from plotly.subplots import make_subplots

from ambit_lab.viz.plot_cursor import CursorPlot, TimeCursor


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def _sent(plot: CursorPlot) -> dict:
    """What the browser receives: the panel's JSON prop."""
    return json.loads(plot.handle._plotly_json_str)


def test_cursor_move_keeps_data_and_revision(server: viser.ViserServer) -> None:
    """A 3-row figure: the cursor is 3 vertical lines at t on the 3 x axes; moving it changes
    only those shapes (same data, same datarevision); showing a new figure bumps the revision."""
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True)
    for r in range(3):
        fig.add_scatter(x=[0, 1, 2], y=[r, r + 1, r], row=r + 1, col=1)
    fig.add_hline(y=0.5, row=1, col=1)
    plot = CursorPlot(server.gui.add_plotly(go.Figure()))
    plot.show(fig)
    first = _sent(plot)
    plot.set_cursor(1.25)
    moved = _sent(plot)
    cursors = [s for s in moved["layout"]["shapes"] if s.get("name") == "cursor"]
    assert [(s["xref"], s["yref"], s["x0"]) for s in cursors] == [
        ("x", "y domain", 1.25),
        ("x2", "y2 domain", 1.25),
        ("x3", "y3 domain", 1.25),
    ]
    assert len(moved["layout"]["shapes"]) == 1 + 3  # the figure's own line kept
    assert moved["data"] == first["data"]
    assert moved["layout"]["datarevision"] == first["layout"]["datarevision"]
    assert plot.stats.cursor_moves == 1 and plot.stats.cursor_ms < 20.0
    plot.show(fig)
    again = _sent(plot)
    assert again["layout"]["datarevision"] != first["layout"]["datarevision"]
    assert [s["x0"] for s in again["layout"]["shapes"] if s.get("name") == "cursor"] == [1.25] * 3


def test_figure_dict_with_numpy_and_nan_is_sent_as_json(server: viser.ViserServer) -> None:
    """A figure dict holding numpy scalars and arrays and a NaN reaches the browser as plain JSON
    (what ``JSON.parse`` accepts): the numbers as numbers, the NaN as null (a gap)."""
    plot = CursorPlot(server.gui.add_plotly(go.Figure()))
    y = np.array([1.0, np.nan, 3.0])
    plot.show(
        {"data": [{"type": "scatter", "x": np.arange(3), "y": y, "opacity": np.float64(0.5)}]}
    )
    raw = plot.handle._plotly_json_str
    assert "NaN" not in raw
    (trace,) = json.loads(raw)["data"]
    assert trace["x"] == [0, 1, 2] and trace["y"] == [1.0, None, 3.0] and trace["opacity"] == 0.5
    with pytest.raises(TypeError, match="holds a complex"):
        plot.show({"data": [{"x": [1j]}]})


def test_time_cursor_throttles_playback_not_pauses(server: viser.ViserServer) -> None:
    """Twenty playback ticks within 0.1 s move the cursor once (the first); a pause moves it at
    once to the exact time; ticks 0.25 s apart each move it."""
    plot = CursorPlot(server.gui.add_plotly(go.Figure()))
    plot.show(go.Figure(go.Scatter(x=[0, 5], y=[0, 1])))
    sent: list[float] = []

    def submit(_: str, fn: Callable[[], None]) -> None:  # run at once, as a worker would
        fn()
        sent.append(plot.cursor_s or 0.0)

    cursor = TimeCursor([plot], submit, period_s=0.25)
    for i in range(20):
        cursor.update(0.05 * i, playing=True)
        time.sleep(0.005)
    assert sent == [0.0]
    cursor.update(0.977, playing=False)
    assert plot.cursor_s == 0.977 and len(sent) == 2
    time.sleep(0.26)
    cursor.update(1.2, playing=True)
    time.sleep(0.26)
    cursor.update(1.5, playing=True)
    assert sent[-2:] == [1.2, 1.5]


def _decoded(value: object) -> object:
    """A value of plotly's JSON with its typed arrays (``{"dtype", "bdata"}``) as lists."""
    if isinstance(value, dict) and "bdata" in value:
        raw = np.frombuffer(base64.b64decode(value["bdata"]), dtype=value["dtype"])
        return [None if np.isnan(v) else float(v) for v in raw.astype(float)]
    if isinstance(value, dict):
        return {k: _decoded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_decoded(v) for v in value]
    return value


def test_figure_is_sent_as_plotly_writes_it(server: viser.ViserServer) -> None:
    """A plotly figure shown without ``to_json`` (``figure_dict``: no deep copy, no base64)
    reaches the browser as the same JSON plotly writes: the same traces, values (NaN as null)
    and layout; the figure itself is left as it was."""
    x = np.linspace(0.0, 1.0, 50)
    y = np.sin(x)
    y[3] = np.nan
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True)
    fig.add_scatter(x=x, y=y, name="a", line={"dash": "dot"}, row=1, col=1)
    fig.add_scatter(x=[0, 1], y=[np.float32(2.5), 3], name="b", row=2, col=1)
    fig.update_layout(title="t", height=300)
    plotly_json = _decoded(json.loads(fig.to_json()))
    plot = CursorPlot(server.gui.add_plotly(go.Figure()))
    plot.show(fig)
    sent = _sent(plot)
    assert _decoded(sent["data"]) == plotly_json["data"]  # type: ignore[index]
    layout = {k: v for k, v in sent["layout"].items() if k != "datarevision"}
    assert layout == plotly_json["layout"]  # type: ignore[index]
    assert "datarevision" not in fig.layout.to_plotly_json()
