"""An inner polyhedral approximation of a 3-D ball, for linear speed and acceleration caps.

The caps ``|v| <= r`` are second-order cones; the QP takes the 13 symmetric slabs
``|d_k . v| <= c r`` over the directions of the axes, face diagonals and body diagonals of a
cube, with ``c`` chosen so that the polytope lies inside the ball (every vertex at radius r).
"""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np


@cache
def slab_directions() -> np.ndarray:
    """The 13 unit directions (13, 3)."""
    dirs = [v for v in itertools.product((-1, 0, 1), repeat=3) if any(v)]
    unique = []
    for v in dirs:
        if tuple(-np.array(v)) not in unique:
            unique.append(v)
    d = np.array(unique, dtype=float)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@cache
def inner_scale() -> float:
    """``c`` such that ``{v : |d_k . v| <= c}`` lies inside the unit ball (its vertices are on
    it): the reciprocal of the largest vertex norm of ``{v : |d_k . v| <= 1}``."""
    d = slab_directions()
    worst = 0.0
    for i, j, k in itertools.combinations(range(len(d)), 3):
        A = d[[i, j, k]]
        if abs(np.linalg.det(A)) < 1e-9:
            continue
        for signs in itertools.product((-1.0, 1.0), repeat=3):
            v = np.linalg.solve(A, np.array(signs))
            if np.all(np.abs(d @ v) <= 1.0 + 1e-9):
                worst = max(worst, float(np.linalg.norm(v)))
    return 1.0 / worst
