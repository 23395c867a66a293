"""The sampled curves' double buffer on a real viser server: a prepared draw is shown by a swap
of visibility (no geometry sent), any other draw is drawn on demand."""

from __future__ import annotations

import numpy as np
import viser

from ambit_lab.viz.sample_buffers import SampleBuffers
from tests.viz.test_fan_view import _curves


def _tube_vertices(buffers: SampleBuffers, i: int) -> list[np.ndarray]:
    return [t.vertices.copy() for t in buffers.views[i].tubes]


def test_a_prepared_draw_is_shown_by_a_swap_and_others_are_drawn(
    server: viser.ViserServer,
) -> None:
    """Prepared curves go to the hidden buffer; showing that array makes it visible and hides
    the other, with the prepared tubes untouched; showing another array draws it first; the
    magnification redraws both buffers; clear hides everything."""
    m = {"x": 1.0}
    buf = SampleBuffers(server, lambda p: m["x"] * p, "/samples", 0.002, 4)
    assert not buf.shown and not any(r.visible for r in buf.roots)
    p1, p2 = _curves(4, 0) + 1.0, _curves(3, 1) + 1.0  # about (1, 1, 1): scaling moves them
    buf.prepare(p1)
    back = buf.back
    assert len(buf.views[back].tubes) == 4 and not buf.roots[back].visible
    assert buf.holds(p1) and not buf.holds(p1.copy())  # by identity: the array prepared
    prepared = _tube_vertices(buf, back)
    nodes = list(buf.views[back].tubes)
    assert buf.show(p1) is True  # swapped, nothing drawn
    assert buf.front == back and buf.roots[back].visible and not buf.roots[1 - back].visible
    assert buf.view.tubes == nodes
    for a, b in zip(_tube_vertices(buf, back), prepared, strict=True):
        np.testing.assert_array_equal(a, b)
    assert buf.show(p2) is False  # not prepared: drawn into the back buffer, then swapped
    assert len(buf.view.tubes) == 3 and buf.roots[buf.front].visible
    assert not buf.roots[buf.back].visible
    # the old front (p1) is now the back buffer and still holds its curves
    assert len(buf.views[buf.back].tubes) == 4
    m["x"] = 2.0
    buf.redraw()
    for view, p in ((buf.view, p2), (buf.views[buf.back], p1)):
        centre = np.mean([t.vertices.mean(axis=0) for t in view.tubes], axis=0)
        # scaled about the origin: the mean vertex moves from about (1, 1, 1) to (2, 2, 2)
        assert np.linalg.norm(centre - 2.0 * p.mean(axis=(0, 1))) < 0.05
    rgb = np.full((3, 3), 200, dtype=np.uint8)
    buf.restyle(rgb, np.full(3, 0.5))
    assert buf.view.tubes[0].opacity == 0.5
    buf.clear()
    assert not buf.shown and not any(r.visible for r in buf.roots)
    assert not buf.views[0].tubes and not buf.views[1].tubes
