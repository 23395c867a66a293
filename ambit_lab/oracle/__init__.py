"""Oracle: descriptors of executed strategies, deduplication into modes, and the structure of
the valid set (paper Sec. IV-A, E0)."""

from ambit_lab.oracle.dedup import DEDUP_THRESHOLD, Selection, farthest_point_selection, mode_count
from ambit_lab.oracle.descriptors import (
    DESCRIPTOR_NAMES,
    DESCRIPTOR_UNITS,
    N_DESCRIPTORS,
    DescriptorScales,
    descriptor,
    raw_descriptor,
)
from ambit_lab.oracle.exceptions import OracleError, OracleInputError
from ambit_lab.oracle.structure import kmeans_labels, silhouette_k2, twonn_dimension

__all__ = [
    "DEDUP_THRESHOLD",
    "DESCRIPTOR_NAMES",
    "DESCRIPTOR_UNITS",
    "N_DESCRIPTORS",
    "DescriptorScales",
    "OracleError",
    "OracleInputError",
    "Selection",
    "descriptor",
    "farthest_point_selection",
    "kmeans_labels",
    "mode_count",
    "raw_descriptor",
    "silhouette_k2",
    "twonn_dimension",
]
