"""The execution figure is plotly JSON that plotly itself accepts (validated), with the
tolerance line and the t_sat / t_rec markers where they belong."""

from __future__ import annotations

import math

import numpy as np
import plotly.graph_objects as go

from ambit_lab.control.tolerance import MILD
from ambit_lab.viz.playback import Series, execution_figure


def _series(n: int = 50) -> Series:
    t = np.linspace(0.0, 2.0, n)
    return Series(t, np.stack([0.01 * t, 0.02 * t], axis=1), 0.05 - 0.01 * t, 0.1 * t)


def test_the_figure_validates_and_marks_tolerance_and_times() -> None:
    fig = execution_figure(_series(), "mild", 0.8, 0.5)
    go.Figure(fig)  # plotly's own validation: raises on any property it does not know
    names = [tr["name"] for tr in fig["data"]]
    assert names == ["left hand [cm]", "right hand [cm]", "CoM margin [cm]", "pelvis [m/s]"]
    np.testing.assert_allclose(fig["data"][1]["y"][-1], 100 * 0.02 * 2.0)
    shapes = fig["layout"]["shapes"]
    tol = [s for s in shapes if s["yref"] == "y" and s["y0"] == s["y1"]]
    assert [s["y0"] for s in tol] == [100 * MILD.pos_m]
    vertical = sorted({s["x0"] for s in shapes if s["x0"] == s["x1"]})
    assert vertical == [0.5, 0.8]
    assert len([s for s in shapes if s["x0"] == 0.8]) == 3  # t_sat on each of the three rows


def test_times_that_never_happen_are_not_marked() -> None:
    fig = execution_figure(_series(), "strict", math.inf, None)
    go.Figure(fig)
    assert not [s for s in fig["layout"]["shapes"] if s["x0"] == s["x1"]]
    assert fig["layout"]["annotations"] == []
