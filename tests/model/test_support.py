"""Support-polygon arithmetic on hand-made shapes."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.model.support import convex_hull, shrink, signed_margin


def test_hull_drops_interior_points_and_is_ccw() -> None:
    """The hull of a square plus interior points is the square, counter-clockwise."""
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.2, 0.7]])
    hull = convex_hull(pts)
    assert len(hull) == 4
    x, y = hull[:, 0], hull[:, 1]
    area2 = np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area2 == pytest.approx(2.0)


def test_signed_margin_inside_and_outside() -> None:
    """Margin is the distance to the nearest edge inside, negative outside."""
    hull = convex_hull(np.array([[0, 0], [2, 0], [2, 1], [0, 1]]))
    assert signed_margin(np.array([1.0, 0.5]), hull) == pytest.approx(0.5)
    assert signed_margin(np.array([1.0, 0.1]), hull) == pytest.approx(0.1)
    assert signed_margin(np.array([3.0, 0.5]), hull) == pytest.approx(-1.0)


def test_shrink_moves_edges_inward() -> None:
    """A point 2 cm inside passes the unshrunk polygon and fails the one shrunk by 3 cm."""
    hull = convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1]]))
    A, b = shrink(hull, 0.03)
    p = np.array([0.02, 0.5])
    assert signed_margin(p, hull) > 0
    assert np.any(A @ p > b)
