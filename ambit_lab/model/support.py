"""Support-polygon geometry in the ground plane (pure arithmetic on (N, 2) point sets)."""

from __future__ import annotations

import numpy as np


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of (N, 2) points, counter-clockwise, no repeated first vertex: (K, 2)."""
    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def halfplanes(hull: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inequalities ``A p <= b`` (A: (K, 2) unit outward normals, b: (K,)) of a CCW hull."""
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals, np.einsum("ij,ij->i", normals, hull)


def signed_margin(point: np.ndarray, hull: np.ndarray) -> float:
    """Distance [m] from a 2-D point to the hull boundary: positive inside, negative outside.

    Inside, this is the exact distance to the nearest edge; outside it is the largest edge
    violation, a lower bound on the distance that is exact in the edge regions.
    """
    A, b = halfplanes(hull)
    return float(np.min(b - A @ np.asarray(point, dtype=float)))


def shrink(hull: np.ndarray, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Half-planes of the hull moved inward by ``margin_m``: ``A p <= b - margin``."""
    A, b = halfplanes(hull)
    return A, b - margin_m
