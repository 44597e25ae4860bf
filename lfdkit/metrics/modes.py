"""Scores of a set of samples against a set of demonstrations: what a generative model is for.

A learner with a distribution over trajectories (the GAN, ProMP) is judged on its samples
(``Learner.sample``), against clean demonstrations it did not train on and those it did:

* ``coverage``: the fraction of the reference demonstrations (e.g. held-out ones) that have a
  sample within ``radius`` (every path is drawn);
* ``precision``: the fraction of the samples within ``radius`` of some reference
  demonstration (no sample lies between the paths, or anywhere else nobody drew);
* :func:`mmd`: the maximum mean discrepancy between samples and held-out demonstrations, with a
  Gaussian kernel on the root mean squared pointwise distance of width :func:`bandwidth` (the
  median such distance between the demonstrations): 0 when the two sets are alike;
* :func:`spread_ratio`: the samples' spread about their mean over the demonstrations' (a single
  trajectory has 0, noise too much);
* :func:`generalisation`: per held-out demonstration, the distance to its nearest sample over
  the distance to its nearest *training* demonstration. A model that replays its training set
  scores about 1; one that learnt the distribution, less.

With ``radius`` the demonstrations' own spread (:func:`spread`), a single trajectory that
averages several paths (a mean, ProMP's mean) scores 0 on coverage and precision as soon as
the paths are further apart than the spread along one path.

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


def _stack(trajectories: Sequence[np.ndarray], n_points: int) -> np.ndarray:
    """``(n, n_points, n_dims)``: every trajectory resampled (by index) to ``n_points``."""
    if len(trajectories) == 0:
        raise DataError("mode metrics: need at least one trajectory")
    return np.stack([resample_to(np.asarray(t, dtype=float), n_points) for t in trajectories])


def rms_distances(first: Sequence[np.ndarray], second: Sequence[np.ndarray]) -> np.ndarray:
    """``(len(first), len(second))`` root mean squared distances between time-aligned samples
    (both sets resampled to the first trajectory of ``second``'s length): the Euclidean
    distance of the trajectories as vectors, over the square root of their number of samples."""
    n_points = len(second[0]) if len(second) else 0
    a, b = _stack(first, n_points), _stack(second, n_points)
    a, b = a.reshape(len(a), -1), b.reshape(len(b), -1)
    norms = np.sum(a**2, 1)[:, None] + np.sum(b**2, 1)[None]
    squared = norms - 2.0 * a @ b.T
    # The expansion's rounding leaves about eps * norms where two trajectories are equal (how
    # much depends on the BLAS): that is a distance of 0, not a tiny positive one.
    squared[squared <= 1e-12 * norms] = 0.0
    return np.sqrt(squared / n_points)


def bandwidth(demos: Sequence[np.ndarray]) -> float:
    """The kernel width of :func:`mmd`: the median root mean squared distance between two
    different demonstrations (the median heuristic). Needs two demonstrations that differ."""
    if len(demos) < 2:
        raise DataError(
            f"mode metrics: the bandwidth needs at least 2 demonstrations, got {len(demos)}"
        )
    between = rms_distances(demos, demos)
    width = float(np.median(between[np.triu_indices(len(demos), 1)]))
    if not width > 0:
        raise DataError("mode metrics: the demonstrations are all the same; no bandwidth")
    return width


def mmd(samples: Sequence[np.ndarray], references: Sequence[np.ndarray], width: float) -> float:
    """The maximum mean discrepancy (biased estimate, its square root) between ``samples`` and
    ``references`` with the kernel ``exp(-d^2 / (2 width^2))`` on the root mean squared
    distance ``d`` (:func:`rms_distances`); in [0, sqrt(2)], 0 for identical sets."""
    if not width > 0:
        raise DataError(f"mode metrics: the kernel width must be > 0, got {width}")

    def kernel(a: Sequence[np.ndarray], b: Sequence[np.ndarray]) -> float:
        return float(np.mean(np.exp(-0.5 * (rms_distances(a, b) / width) ** 2)))

    squared = kernel(samples, samples) + kernel(references, references)
    squared -= 2.0 * kernel(samples, references)
    return float(np.sqrt(max(squared, 0.0)))


def rms_spread(trajectories: Sequence[np.ndarray]) -> float:
    """The root mean squared distance of the trajectories (resampled to the first's length)
    from their pointwise mean; 0 for one trajectory or identical ones."""
    stacked = _stack(trajectories, len(trajectories[0]))
    return float(np.sqrt(np.mean(np.sum((stacked - stacked.mean(axis=0)) ** 2, axis=-1))))


def spread_ratio(samples: Sequence[np.ndarray], demos: Sequence[np.ndarray]) -> float:
    """:func:`rms_spread` of the samples over that of the demonstrations: 0 for a learner
    that repeats one trajectory, about 1 for one that draws as widely as the demonstrations."""
    own = rms_spread(demos)
    if not own > 0:
        raise DataError("mode metrics: the demonstrations are all the same; no spread to compare")
    return rms_spread(samples) / own


def generalisation(
    samples: Sequence[np.ndarray],
    held_out: Sequence[np.ndarray],
    training: Sequence[np.ndarray],
    kind: Distance = "pointwise",
) -> np.ndarray:
    """``(len(held_out),)``: for each held-out demonstration, the distance to its nearest
    sample over the distance to its nearest training demonstration (both clean). About 1 for a
    learner that replays its training set, below 1 for one whose samples come nearer to
    demonstrations it never saw than the training demonstrations do."""
    to_samples = distances(samples, held_out, kind).min(axis=0)
    to_training = distances(training, held_out, kind).min(axis=0)
    if np.any(to_training <= 0):
        raise DataError("mode metrics: a held-out demonstration equals a training one")
    return to_samples / to_training
