"""The strategy-coordinate figure: every candidate once per coordinate, coloured and dashed as
the 3-D fan, in one trace per line or in one trace per style; simplified curves stay within
their tolerance; a figure plotly accepts."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from ambit_lab.viz.coords_figure import (
    COORD_SCALE,
    SIMPLIFY_TOL,
    CoordLines,
    CurveStyle,
    coord_names,
    coordinate_figure,
)
from ambit_lab.viz.fan import STRUCK_RGB, fan_styles

NAMES = coord_names(("waist_roll_joint", "waist_yaw_joint"))


def _lines(k: int, n: int, mask: np.ndarray, valid: np.ndarray, sel: int) -> CoordLines:
    rng = np.random.default_rng(0)
    rgb, opacity = fan_styles(valid, mask, sel)
    z = np.cumsum(rng.normal(scale=0.004, size=(k, n, 8)), axis=1)  # smooth-ish walks
    return CoordLines(
        t_s=0.05 * np.arange(n),
        z_dev=z,
        labels=tuple(f"{i:02d} c" for i in range(k)),
        style=CurveStyle(rgb, opacity, ~mask, np.arange(k) == sel),
    )


VALID = np.array([True, False, True, True, False])
MASK = np.array([True, True, False, True, False])


def _styles(fig: dict) -> dict[tuple[str, int, int], dict]:
    """(kind, coordinate, line) -> its trace, each line once."""
    out: dict[tuple[str, int, int], dict] = {}
    for tr in fig["data"]:
        m = tr["meta"]
        for k in m["k"]:
            key = (m["kind"], m["coord"], k)
            assert key not in out, f"{key} in two traces"
            out[key] = tr
    return out


def test_one_trace_per_candidate_and_coordinate_styled_as_the_fan() -> None:
    """per_candidate: 5 candidates and 3 samples give 8 x (5 + 3) traces; each oracle trace
    has its candidate's fan colour, struck-out ones are dotted at the struck opacity, the
    selected one is wider; y holds the deviation in display units; plotly validates it."""
    oracle = _lines(5, 40, MASK, VALID, sel=3)
    samples = _lines(3, 30, np.ones(3, bool), np.ones(3, bool), sel=0)
    fig = coordinate_figure(oracle, samples, NAMES, "rev-1", per_candidate=True, tol=0.0)
    assert NAMES[-2:] == ("waist roll [deg]", "waist yaw [deg]")
    assert len(fig["data"]) == 8 * (5 + 3)
    rgb, opacity = fan_styles(VALID, MASK, 3)
    for i, tr in enumerate(fig["data"][:40]):
        c, k = divmod(i, 5)
        assert tr["meta"] == {"kind": "oracle", "k": [k], "coord": c}
        assert tr["line"]["color"] == "rgb({},{},{})".format(*rgb[k])
        assert tr["line"]["dash"] == ("dot" if not MASK[k] else "solid")
        assert tr["opacity"] == round(float(opacity[k]), 3)
        np.testing.assert_allclose(tr["y"], COORD_SCALE[c] * oracle.z_dev[k, :, c], atol=6e-3)
    struck = [tr for tr in fig["data"][:40] if tr["line"]["dash"] == "dot"]
    assert len(struck) == 8 * int((~MASK).sum())
    assert all(tr["line"]["color"] == "rgb({},{},{})".format(*STRUCK_RGB) for tr in struck)
    assert {tr["line"]["width"] for tr in fig["data"][:40] if tr["meta"]["k"] == [3]} == {2.5}
    assert all(tr["meta"]["kind"] == "sample" for tr in fig["data"][40:])
    assert {tr["line"]["dash"] for tr in fig["data"][40:]} == {"dash"}  # all 3 pass the filters
    assert fig["layout"]["datarevision"] == "rev-1"
    go.Figure(fig)  # raises on anything plotly does not accept


def test_merged_traces_hold_every_line_once_in_its_style() -> None:
    """By default lines of one style share a trace: far fewer traces, yet every (coordinate,
    candidate) sits in exactly one trace with the per-line style; the selected candidate's
    traces come last; a simplified line stays within the tolerance of every sample; plotly
    validates the figure."""
    oracle = _lines(5, 80, MASK, VALID, sel=3)
    samples = _lines(3, 60, np.ones(3, bool), np.ones(3, bool), sel=1)
    per_line = _styles(coordinate_figure(oracle, samples, NAMES, "r", per_candidate=True))
    fig = coordinate_figure(oracle, samples, NAMES, "r")
    merged = _styles(fig)
    # oracle: valid, invalid, struck out (valid or not), selected; samples: passing, chosen
    assert len(fig["data"]) == 8 * (4 + 2) < 8 * (5 + 3)
    assert (
        set(merged)
        == set(per_line)
        == {
            *(("oracle", c, k) for c in range(8) for k in range(5)),
            *(("sample", c, k) for c in range(8) for k in range(3)),
        }
    )
    for key, tr in merged.items():
        assert (tr["line"], tr["opacity"]) == (per_line[key]["line"], per_line[key]["opacity"])
    assert fig["data"][-1]["line"]["width"] == 2.5
    # the merged trace of (coordinate 2, candidate 0): its points between gaps, in order
    tr = merged[("oracle", 2, 0)]
    x, y = np.array(tr["x"], dtype=float), np.array(tr["y"], dtype=float)
    gaps = np.flatnonzero(np.isnan(x))
    part = tr["meta"]["k"].index(0)
    lo = 0 if part == 0 else gaps[part - 1] + 1
    hi = gaps[part] if part < len(gaps) else len(x)
    span = np.array([np.ptp(oracle.t_s), np.ptp(COORD_SCALE[2] * oracle.z_dev[:, :, 2])])
    true = np.column_stack([oracle.t_s, COORD_SCALE[2] * oracle.z_dev[0, :, 2]]) / span
    drawn = np.column_stack([x[lo:hi], y[lo:hi]]) / span
    assert len(drawn) < len(true)  # simplified
    a, b = drawn[:-1], drawn[1:]  # the drawn segments, in the plot's normalised frame
    u = np.clip(
        np.einsum("snd,sd->sn", true[None] - a[:, None], b - a) / ((b - a) ** 2).sum(1)[:, None],
        0,
        1,
    )
    dist = np.linalg.norm(a[:, None] + u[..., None] * (b - a)[:, None] - true[None], axis=2)
    assert dist.min(axis=0).max() <= SIMPLIFY_TOL + 1e-3  # (+ the 0.01 rounding of y)
    go.Figure(fig)
