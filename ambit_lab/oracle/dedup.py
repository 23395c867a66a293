"""Deduplication of valid candidates by farthest-point selection (paper Sec. IV-A).

Greedy farthest-point sampling over scaled (dimensionless) descriptors: start from one point,
then repeatedly add the point farthest from every representative chosen so far, and stop when
that farthest point is within ``threshold`` of a representative. Two guarantees follow: every
point lies within ``threshold`` of its nearest representative, and representatives are more
than ``threshold`` apart. The number of representatives is the episode's mode count.

The default threshold is 1.0, one scale unit (5 cm of pelvis translation, 5 deg of pelvis
rotation or waist, 3 cm of CoM, 0.25 s of onset, or a mix whose scaled norm is 1): the paper
gives the scales but not the threshold, so the project chooses it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ambit_lab.oracle.exceptions import OracleInputError

DEDUP_THRESHOLD = 1.0  # stop distance, in scale units (scaled descriptors are dimensionless)


class Selection(NamedTuple):
    """Result of farthest-point selection over M points.

    Attributes:
        representatives: indices (R,) into the points, in the order chosen.
        assignment: for every point (M,), the index into ``representatives`` of its nearest
            representative.
        distance: distance (M,) of every point to that representative (scale units).
    """

    representatives: np.ndarray
    assignment: np.ndarray
    distance: np.ndarray

    @property
    def mode_count(self) -> int:
        """Number of representatives."""
        return len(self.representatives)


def farthest_point_selection(
    X: np.ndarray, threshold: float = DEDUP_THRESHOLD, first: int = 0
) -> Selection:
    """Representatives of points ``X`` by greedy farthest-point selection.

    Args:
        X: scaled descriptors (M, D); M = 0 gives no representatives.
        threshold: stop once the farthest point is within this distance of a representative
            (>= 0; 0 keeps every distinct point).
        first: index of the first representative (the oracle passes its reactive candidate).

    Returns:
        The representatives, the assignment of every point and its distance.

    Raises:
        OracleInputError: on a non-2-D or non-finite ``X``, a negative threshold or a ``first``
            out of range.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or not np.all(np.isfinite(X)):
        raise OracleInputError("X", f"expected finite (M, D) points; got shape {X.shape}")
    if not threshold >= 0.0:
        raise OracleInputError("threshold", f"must be >= 0; got {threshold}")
    m = len(X)
    if m == 0:
        empty = np.zeros(0, dtype=int)
        return Selection(empty, empty, np.zeros(0))
    if not 0 <= first < m:
        raise OracleInputError("first", f"must index one of the {m} points; got {first}")
    reps = [first]
    dist = np.linalg.norm(X - X[first], axis=1)  # (M,) to the nearest representative
    assign = np.zeros(m, dtype=int)
    while True:
        far = int(np.argmax(dist))
        if dist[far] <= threshold:
            break
        d_new = np.linalg.norm(X - X[far], axis=1)
        closer = d_new < dist
        assign[closer] = len(reps)
        dist = np.where(closer, d_new, dist)
        reps.append(far)
    return Selection(np.array(reps, dtype=int), assign, dist)


def mode_count(X: np.ndarray, threshold: float = DEDUP_THRESHOLD) -> int:
    """Number of representatives of ``X`` (M, D) (see :func:`farthest_point_selection`)."""
    return farthest_point_selection(X, threshold).mode_count
