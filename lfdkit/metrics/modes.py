"""Coverage and precision of a set of samples against a set of demonstrations (several modes).

A class drawn along several paths (LASA's ``Multi_Models_*``, a letter written in two styles)
is learnt well when samples follow every path and none lies between them. With ``radius``
the demonstrations' own spread (:func:`spread`):

* ``coverage``: the fraction of the reference demonstrations (e.g. held-out ones) that have a
  sample within ``radius``: every path is drawn;
* ``precision``: the fraction of the samples within ``radius`` of some reference
  demonstration: no sample lies between the paths (or anywhere else nobody drew).

A single trajectory that averages the paths (a mean, ProMP's mean) scores 0 on both as soon
as the paths are further apart than the spread along one path.

Distances (``kind``): ``pointwise``, the mean Euclidean distance between samples of the same
index after resampling the first trajectory to the second's length (units of the
trajectories; sensitive to timing, like the ``mse`` metric), or ``dtw``, the ``dtw`` metric
(``sqrt`` of the smallest sum of squared point distances along a monotone alignment).

These score sets of trajectories, not one candidate against one reference, so they are
functions here rather than entries of the ``METRICS`` registry (whose metrics are pairwise).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from lfdkit.errors import DataError
from lfdkit.metrics.trajectory import check_pair, dtw, resample_to

Distance = Literal["pointwise", "dtw"]


def trajectory_distance(candidate: np.ndarray, reference: np.ndarray, kind: Distance) -> float:
    """The ``kind`` distance (see the module doc) of two ``(n_points, n_dims)`` trajectories."""
    if kind == "dtw":
        return dtw(candidate, reference)
    if kind != "pointwise":
        raise DataError(f"mode metrics: distance must be 'pointwise' or 'dtw', got {kind!r}")
    candidate, reference = check_pair("pointwise", candidate, reference)
    aligned = resample_to(candidate, len(reference))
    return float(np.mean(np.linalg.norm(aligned - reference, axis=1)))


def distances(
    samples: Sequence[np.ndarray], references: Sequence[np.ndarray], kind: Distance = "pointwise"
) -> np.ndarray:
    """``(len(samples), len(references))`` distances between every sample and reference."""
    if len(samples) == 0 or len(references) == 0:
        raise DataError(
            f"mode metrics: need at least one sample and one reference, got {len(samples)} "
            f"samples and {len(references)} references"
        )
    return np.array([[trajectory_distance(s, r, kind) for r in references] for s in samples])


def spread(demos: Sequence[np.ndarray], kind: Distance = "pointwise") -> float:
    """The demonstrations' own spread: the largest distance from a demonstration to its nearest
    other one, i.e. the smallest radius within which every demonstration has a neighbour.

    Demonstrations of one path have their nearest neighbour on the same path, so when the
    paths are well apart this is the spread along one path, not the distance between paths.
    Needs at least two demonstrations.
    """
    if len(demos) < 2:
        raise DataError(
            f"mode metrics: the spread needs at least 2 demonstrations, got {len(demos)}"
        )
    between = distances(demos, demos, kind)
    np.fill_diagonal(between, np.inf)
    return float(between.min(axis=1).max())


def coverage(
    samples: Sequence[np.ndarray],
    references: Sequence[np.ndarray],
    radius: float,
    kind: Distance = "pointwise",
) -> float:
    """The fraction of ``references`` with a sample closer than ``radius``."""
    return float(np.mean(distances(samples, references, kind).min(axis=0) < radius))


def precision(
    samples: Sequence[np.ndarray],
    references: Sequence[np.ndarray],
    radius: float,
    kind: Distance = "pointwise",
) -> float:
    """The fraction of ``samples`` closer than ``radius`` to some reference."""
    return float(np.mean(distances(samples, references, kind).min(axis=1) < radius))
