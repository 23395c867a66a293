"""The eight strategy coordinates over time as a plotly figure (a JSON dict): one subplot per
coordinate (pelvis position x, y, z [cm], pelvis rotation vector x, y, z [deg], the two waist
angles [deg], all deviations from home), one line per oracle candidate coloured as the 3-D fan
(:func:`~ambit_lab.viz.fan.fan_styles`: valid green, invalid orange, struck out grey, dotted
and faded, the selected one blue and wider) and one dashed line per drawn sample
(:func:`~ambit_lab.viz.fan.sample_styles`).

The lines of one style in one subplot share a trace (about 50 traces for
41 candidates and 16 samples instead of 456): in headless Chromium a ``Plotly.react`` of the
figure with one trace per line took 350-600 ms, whatever changed, which a time cursor moving
at 4 Hz cannot afford. Each trace's ``meta`` says ``{"kind": "oracle" | "sample",
"coord": c, "k": [the lines it holds]}``; ``per_candidate=True`` gives one trace per line.
Each line keeps the samples Ramer-Douglas-Peucker keeps at half a percent of the subplot's
height. Built as plain dicts (plotly's validation of 300-odd traces costs about 0.25 s); plotly
accepts the result (a test checks it).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ambit_lab.control.strategy import N_COORDS
from ambit_lab.viz.lines import simplify_polyline
from ambit_lab.viz.plot_cursor import axis_suffix, subplot_layout

#: Display scale of each coordinate: metres to cm, radians to degrees.
COORD_SCALE = (100.0, 100.0, 100.0, *(math.degrees(1.0),) * 5)
POSITION_NAMES = ("pelvis x [cm]", "pelvis y [cm]", "pelvis z [cm]")
ROTATION_NAMES = ("pelvis rot x [deg]", "pelvis rot y [deg]", "pelvis rot z [deg]")
SELECTED_WIDTH = 2.5  # [px]
LINE_WIDTH = 1.0  # [px]
SIMPLIFY_TOL = 0.005  # a drawn curve stays within 0.5% of its subplot's height of every sample


def coord_names(waist_joint_names: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """Subplot titles of the 8 coordinates, the waist's from its joint names
    (``waist_roll_joint`` -> ``waist roll [deg]``)."""
    waist = tuple(f"{n.removesuffix('_joint').replace('_', ' ')} [deg]" for n in waist_joint_names)
    return POSITION_NAMES + ROTATION_NAMES + waist


class CurveStyle(NamedTuple):
    """Styles of K lines: colours (K, 3) uint8, opacities (K,), dotted (K,) (struck out),
    wide (K,) (selected or chosen)."""

    rgb: np.ndarray
    opacity: np.ndarray
    dotted: np.ndarray
    wide: np.ndarray


class CoordLines(NamedTuple):
    """K curves of the 8 coordinates: times (N,) [s], deviations (K, N, 8) [m, rad], labels
    (K,), styles."""

    t_s: np.ndarray
    z_dev: np.ndarray
    labels: tuple[str, ...]
    style: CurveStyle


def _simplified(t: np.ndarray, y: np.ndarray, span_y: float, tol: float) -> np.ndarray:
    """Indices of the samples of a curve y(t) (N,) kept by Ramer-Douglas-Peucker at ``tol``,
    with t normalised by its span and y by ``span_y`` (the subplot's): a fraction of the plot's
    width and height."""
    span_t = float(np.ptp(t)) or 1.0
    pts = np.column_stack([t / span_t, y / span_y, np.zeros(len(t))])
    return simplify_polyline(pts, tol)


#: Each line's points as drawn, per coordinate: ``points[c][k] = (x, y)`` ([s], display units).
Points = list[list[tuple[list[float], list[float]]]]


def curve_points(lines: CoordLines, tol: float = SIMPLIFY_TOL) -> Points:
    """The points drawn of K lines: each simplified at ``tol`` of its subplot's span (0: every
    sample), y rounded to 0.01 of its unit (0.1 mm, 0.01 deg). The costly part of a figure
    (about 0.2 s for 41 candidates): compute once per data, restyle freely."""
    t = np.asarray(lines.t_s, dtype=float)
    out: Points = []
    for c in range(N_COORDS):
        y_all = COORD_SCALE[c] * np.asarray(lines.z_dev[..., c])
        span = float(np.ptp(y_all)) or 1.0
        row = []
        for y in y_all:
            idx = _simplified(t, y, span, tol) if tol > 0 else np.arange(len(t))
            row.append((np.round(t[idx], 3).tolist(), np.round(y[idx], 2).tolist()))
        out.append(row)
    return out


#: A curve's style: (colour, dash, width [px], opacity).
Style = tuple[str, str, float, float]
HOVER = "%{text}<br>t %{x:.2f} s: %{y:.2f}<extra></extra>"


def _styles(lines: CoordLines, dash: str) -> list[Style]:
    """Each line's style (K,), the same in every subplot."""
    st = lines.style
    return [
        (
            "rgb({},{},{})".format(*(int(v) for v in st.rgb[k])),
            "dot" if st.dotted[k] else dash,
            SELECTED_WIDTH if st.wide[k] else LINE_WIDTH,
            round(float(st.opacity[k]), 3),
        )
        for k in range(len(lines.labels))
    ]


def _trace(c: int, kind: str, ks: list[int], style: Style) -> dict[str, Any]:
    color, dash, width, opacity = style
    ax = axis_suffix(c)
    return {
        "type": "scatter",
        "mode": "lines",
        "xaxis": f"x{ax}",
        "yaxis": f"y{ax}",
        "meta": {"kind": kind, "k": ks, "coord": c},
        "line": {"color": color, "width": width, "dash": dash},
        "opacity": opacity,
        "showlegend": False,
    }


def _lines(lines: CoordLines, points: Points, kind: str, dash: str) -> list[dict[str, Any]]:
    """One trace per line per coordinate (trace i: coordinate i // K, line i % K)."""
    styles = _styles(lines, dash)
    out = []
    for c in range(N_COORDS):
        for k, label in enumerate(lines.labels):
            x, y = points[c][k]
            tr = _trace(c, kind, [k], styles[k])
            tr |= {"x": x, "y": y, "name": label}
            tr["hovertemplate"] = f"{label}<br>t %{{x:.2f}} s: %{{y:.2f}}<extra></extra>"
            out.append(tr)
    return out


def _merged(lines: CoordLines, points: Points, kind: str, dash: str) -> list[dict[str, Any]]:
    """The lines of one style in one subplot joined into one trace (curves separated by a
    gap), styles in first-seen order: about 6 traces per subplot instead of one per curve.
    Each point's ``text`` is its curve's label (the hover names the candidate); ``meta["k"]``
    lists the curves, in order."""
    groups: dict[Style, list[int]] = {}
    for k, style in enumerate(_styles(lines, dash)):
        groups.setdefault(style, []).append(k)
    names = [label.split()[0] for label in lines.labels]
    out = []
    for c in range(N_COORDS):
        for style, ks in groups.items():
            x: list[float | None] = []
            y: list[float | None] = []
            text: list[str] = []
            for k in ks:
                if x:
                    x.append(None)
                    y.append(None)
                    text.append("")
                px, py = points[c][k]
                x += px
                y += py
                text += [names[k]] * len(px)
            tr = _trace(c, kind, list(ks), style)
            out.append(tr | {"x": x, "y": y, "text": text, "hovertemplate": HOVER})
    return out


def coordinate_figure(
    oracle: CoordLines,
    samples: CoordLines | None,
    names: tuple[str, ...],
    revision: str,
    *,
    per_candidate: bool = False,
    tol: float = SIMPLIFY_TOL,
    points: tuple[Points, Points | None] | None = None,
) -> dict[str, Any]:
    """The figure (plotly JSON) of the oracle candidates' and the samples' coordinates.

    Args:
        oracle: the fan's K candidates.
        samples: the drawn samples (None: none drawn).
        names: the 8 subplot titles (:func:`coord_names`).
        revision: the data's revision (``layout.datarevision``).
        per_candidate: one trace per curve per coordinate (8 (K + S) traces); by default the
            curves of one style in one subplot share a trace: in
            headless Chromium ``Plotly.react`` of 328 traces took 350-600 ms, whatever changed.
        tol: each curve keeps the samples Ramer-Douglas-Peucker keeps at this fraction of its
            subplot's span (0: every sample).
        points: the oracle's and the samples' :func:`curve_points` of these lines, computed
            before (None: computed here at ``tol``).
    """
    layout = subplot_layout(4, 2, tuple(names), v_gap=0.08)
    layout.update(
        datarevision=revision,
        showlegend=False,
        hovermode="closest",
        margin={"l": 30, "r": 8, "t": 22, "b": 24},
        font={"size": 9},
    )
    for ann in layout.get("annotations", []):
        ann["font"] = {"size": 10}
    for i in (6, 7):
        layout[f"xaxis{axis_suffix(i)}"]["title"] = {"text": "t [s]", "standoff": 2}
    if points is None:
        points = (
            curve_points(oracle, tol),
            None if samples is None else curve_points(samples, tol),
        )
    build = _lines if per_candidate else _merged
    data = build(oracle, points[0], "oracle", "solid")
    if samples is not None and len(samples.labels) and points[1] is not None:
        data += build(samples, points[1], "sample", "dash")
    if not per_candidate:  # the wide (selected, chosen) lines drawn last, on top
        data = sorted(data, key=lambda tr: tr["line"]["width"] > LINE_WIDTH)
    return {"data": data, "layout": layout}


__all__ = [
    "COORD_SCALE",
    "CoordLines",
    "CurveStyle",
    "Points",
    "coord_names",
    "coordinate_figure",
    "curve_points",
]
