"""Trajectory metrics.

Every function takes ``candidate`` and ``reference`` as ``(n_points, n_dims)`` arrays in the same
units. Point-wise metrics (MSE, RMSE, DCA, Procrustes) first resample the candidate to the
reference's length, uniformly in sample index (i.e. in normalised time). Alignment metrics
(DTW, Fréchet) compare the curves as they are.

* ``mse``: mean over samples of the squared Euclidean distance.
* ``dtw``: ``sqrt`` of the smallest sum of squared point distances along a monotone alignment
  (the convention of tslearn's ``dtw``).
* ``frechet``: discrete Fréchet distance.
* ``dca``: distance correlation (Székely's V-statistic, the value of ``dcor``'s
  ``distance_correlation``, against which it is tested) between the paired samples: 1 for any
  rotation, uniform scaling and translation of the reference, 0 for independent curves.
* ``procrustes``: RMS residual after the best similarity alignment (rotation without
  reflection, uniform scale, translation) of the candidate onto the reference, divided by the
  reference's RMS radius: 0 for a similar shape.
* ``jerk``: mean squared third derivative with respect to normalised time (the trajectory's
  duration taken as 1), ``units^2``.
* ``start_error`` / ``goal_error``: distance between first / last points.

Inputs need at least one point each, the same ``n_dims`` and finite coordinates; anything else
raises :class:`~lfdkit.errors.DataError` naming the metric. Degenerate inputs have defined
values: ``dca`` is 0 when either trajectory is a single repeated point (distance correlation's
convention for zero distance variance), ``procrustes`` is 0 against such a reference (the best
similarity shrinks the candidate onto it), and ``jerk`` is 0 below 4 points. Distances are
computed from coordinate differences, so the metrics are as exact far from the origin as near it,
and every metric is right for values anywhere in the range lfdkit accepts (1e-100 to 1e100:
``dca`` brings both trajectories to unit extent first).
"""

from __future__ import annotations

import numpy as np

from lfdkit.budget import FLOAT64, check_memory
from lfdkit.errors import DataError
from lfdkit.metrics.base import Metric
from lfdkit.registry import METRICS

#: How many ``(n_candidate, n_reference)`` float64 matrices a metric holds at its peak (the
#: others hold a few arrays of their inputs' size): dynamic programmes hold the cost and the
#: accumulated cost, distance correlation two distance matrices, their centred copies and
#: products (for the candidate resampled to the reference's length).
PAIRWISE_MATRICES = {"dtw": 2, "frechet": 2, "dca": 6}
#: Below this, a metric's peak is not worth the check (reading the memory limits costs more).
CHECKED_FROM_BYTES = 64 << 20


def peak_bytes(name: str, n_candidate: int, n_reference: int) -> float:
    """Memory the metric ``name`` takes at its peak for trajectories of these lengths."""
    if name == "dca":
        n_candidate = n_reference  # resampled to the reference first
    return FLOAT64 * PAIRWISE_MATRICES.get(name, 0) * float(n_candidate + 1) * (n_reference + 1)


def check_peak(name: str, n_candidate: int, n_reference: int) -> None:
    """:class:`~lfdkit.errors.ConfigError` when the metric ``name`` would take more memory
    than is available (:func:`lfdkit.budget.check_memory`), before it allocates it."""
    n_bytes = peak_bytes(name, n_candidate, n_reference)
    if n_bytes > CHECKED_FROM_BYTES:
        check_memory(
            n_bytes,
            f"metric '{name}' on trajectories of {n_candidate} and {n_reference} points",
            "resample the demonstrations (preprocess.filters.resample.n_points) or leave "
            f"'{name}' out of metrics",
        )


def check_trajectory(name: str, role: str, positions: object) -> np.ndarray:
    """``positions`` as a finite float ``(n_points >= 1, n_dims >= 1)`` array, else DataError.

    Args:
        name: the metric, for the message.
        role: ``"candidate"`` or ``"reference"``.
    """
    try:
        array = np.asarray(positions, dtype=float)
    except (TypeError, ValueError) as err:
        raise DataError(f"metric '{name}': {role} is not an array of numbers ({err})") from err
    if array.ndim != 2 or array.shape[0] < 1 or array.shape[1] < 1:
        raise DataError(
            f"metric '{name}': {role} has shape {array.shape}; expected (n_points, n_dims) "
            "with at least one point"
        )
    finite = np.isfinite(array).all(axis=1)
    if not finite.all():
        raise DataError(
            f"metric '{name}': {role} has NaN or inf at point {int(np.argmin(finite))}; "
            "only finite trajectories can be scored"
        )
    return array


def check_pair(name: str, candidate: object, reference: object) -> tuple[np.ndarray, np.ndarray]:
    """Both trajectories checked by :func:`check_trajectory`, with the same ``n_dims``."""
    candidate = check_trajectory(name, "candidate", candidate)
    reference = check_trajectory(name, "reference", reference)
    if candidate.shape[1] != reference.shape[1]:
        raise DataError(
            f"metric '{name}': candidate is {candidate.shape[1]}D but reference is "
            f"{reference.shape[1]}D; compare trajectories in the same space (both in dataset "
            "units, or both preprocessed)"
        )
    return candidate, reference


def resample_to(positions: np.ndarray, n_points: int) -> np.ndarray:
    """``positions`` linearly interpolated at ``n_points`` samples uniform in index."""
    if len(positions) == n_points:
        return positions
    old = np.linspace(0.0, 1.0, len(positions))
    new = np.linspace(0.0, 1.0, n_points)
    return np.stack([np.interp(new, old, positions[:, k]) for k in range(positions.shape[1])], 1)


def _mean_squared_distance(candidate: np.ndarray, reference: np.ndarray) -> float:
    aligned = resample_to(candidate, len(reference))
    return float(np.mean(np.sum((aligned - reference) ** 2, axis=1)))


def mse(candidate: np.ndarray, reference: np.ndarray) -> float:
    return _mean_squared_distance(*check_pair("mse", candidate, reference))


def rmse(candidate: np.ndarray, reference: np.ndarray) -> float:
    return float(np.sqrt(_mean_squared_distance(*check_pair("rmse", candidate, reference))))


def _distances(a: np.ndarray, b: np.ndarray, kind: str) -> np.ndarray:
    """``(len(a), len(b))`` point distances (``"euclidean"`` or ``"sqeuclidean"``).

    From coordinate differences: ``|a|^2 + |b|^2 - 2 a.b`` would cancel every digit of the
    distances between curves far from the origin.
    """
    from scipy.spatial.distance import cdist

    return cdist(a, b, kind)


def _kernels():
    from lfdkit.metrics import _dp

    return _dp


def _checked(name: str, candidate: object, reference: object) -> tuple[np.ndarray, np.ndarray]:
    """:func:`check_pair`, then :func:`check_peak` for the pair's lengths."""
    candidate, reference = check_pair(name, candidate, reference)
    check_peak(name, len(candidate), len(reference))
    return candidate, reference


def dtw(candidate: np.ndarray, reference: np.ndarray) -> float:
    costs = _distances(*_checked("dtw", candidate, reference), "sqeuclidean")
    return float(np.sqrt(_kernels().dtw_accumulated(costs)))


def frechet(candidate: np.ndarray, reference: np.ndarray) -> float:
    costs = _distances(*_checked("frechet", candidate, reference), "euclidean")
    return float(_kernels().frechet_accumulated(costs))


def _centred_distances(points: np.ndarray) -> np.ndarray:
    """The double-centred ``(n, n)`` matrix of pairwise distances between ``points``."""
    distances = _distances(points, points, "euclidean")
    row_means = distances.mean(axis=1)
    return distances - row_means[:, None] - row_means[None, :] + row_means.mean()


def _unit_extent(points: np.ndarray) -> np.ndarray:
    """``points`` moved to their mean and divided by their largest coordinate there, so that
    their distances are about 1 whatever the units (distance correlation does not change)."""
    centred = points - points.mean(axis=0)
    extent = float(np.max(np.abs(centred)))
    return centred / extent if extent > 0 else centred


def distance_correlation(x: np.ndarray, y: np.ndarray) -> float:
    """Distance correlation of paired samples ``x`` ``(n, p)`` and ``y`` ``(n, q)`` (V-statistic).

    A few milliseconds of numpy for a few hundred points; 0 when either sample has no distance
    variance (a single repeated point). Each sample is brought to unit extent first: the
    statistic multiplies four distances, which would overflow for values of 1e80 and underflow
    for values of 1e-80 (inside the accepted range of 1e+-100) and report 0 for equal shapes.
    """
    a, b = _centred_distances(_unit_extent(x)), _centred_distances(_unit_extent(y))
    covariance = float(np.mean(a * b))
    variance = float(np.sqrt(np.mean(a * a) * np.mean(b * b)))
    if variance <= 0.0 or not np.isfinite(variance):
        return 0.0
    return float(np.sqrt(min(max(covariance / variance, 0.0), 1.0)))


def dca(candidate: np.ndarray, reference: np.ndarray) -> float:
    candidate, reference = _checked("dca", candidate, reference)
    return distance_correlation(resample_to(candidate, len(reference)), reference)


def similarity_align(candidate: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``candidate`` mapped by the similarity that best fits it onto ``reference`` (Umeyama)."""
    source_mean, target_mean = candidate.mean(0), reference.mean(0)
    source, target = candidate - source_mean, reference - target_mean
    u, singular, vt = np.linalg.svd(target.T @ source)
    sign = np.ones(len(singular))
    sign[-1] = np.sign(np.linalg.det(u @ vt)) or 1.0
    rotation = (u * sign) @ vt
    variance = float(np.sum(source**2))
    scale = float(np.sum(singular * sign)) / variance if variance > 0 else 0.0
    return target_mean + scale * source @ rotation.T


def procrustes(candidate: np.ndarray, reference: np.ndarray) -> float:
    candidate, reference = check_pair("procrustes", candidate, reference)
    aligned = similarity_align(resample_to(candidate, len(reference)), reference)
    radius = np.sqrt(np.mean(np.sum((reference - reference.mean(0)) ** 2, axis=1)))
    residual = np.sqrt(np.mean(np.sum((aligned - reference) ** 2, axis=1)))
    return float(residual / radius) if radius > 0 else float(residual)


def jerk(candidate: np.ndarray, reference: np.ndarray | None = None) -> float:
    candidate = check_trajectory("jerk", "candidate", candidate)
    if len(candidate) < 4:
        return 0.0
    dt = 1.0 / (len(candidate) - 1)
    third = np.diff(candidate, n=3, axis=0) / dt**3
    return float(np.mean(np.sum(third**2, axis=1)))


def start_error(candidate: np.ndarray, reference: np.ndarray) -> float:
    candidate, reference = check_pair("start_error", candidate, reference)
    return float(np.linalg.norm(candidate[0] - reference[0]))


def goal_error(candidate: np.ndarray, reference: np.ndarray) -> float:
    candidate, reference = check_pair("goal_error", candidate, reference)
    return float(np.linalg.norm(candidate[-1] - reference[-1]))


FUNCTIONS = {
    "mse": mse,
    "rmse": rmse,
    "dtw": dtw,
    "frechet": frechet,
    "dca": dca,
    "procrustes": procrustes,
    "jerk": jerk,
    "start_error": start_error,
    "goal_error": goal_error,
}


#: Each metric's unit (``{u}``: the data's), reported beside the scores (``metric_units``).
UNITS = {
    "mse": "{u}^2",
    "dca": "",
    "procrustes": "",
    "jerk": "{u}^2 per normalised time^6 (mean squared third derivative, time from 0 to 1)",
}


def _register(name: str, function, candidate_only: bool = False) -> None:
    doc = f"The ``{name}`` metric; see :mod:`lfdkit.metrics.trajectory`."
    cls = type(
        f"{name.title().replace('_', '')}Metric",
        (Metric,),
        {
            "__call__": lambda self, candidate, reference: function(candidate, reference),
            "peak_bytes": lambda self, n_candidate, n_reference: peak_bytes(
                name, n_candidate, n_reference
            ),
            "__doc__": doc,
            "__module__": __name__,
            "candidate_only": candidate_only,
            "unit": UNITS.get(name, "{u}"),
        },
    )
    METRICS.register(name)(cls)


for _name, _function in FUNCTIONS.items():
    _register(_name, _function, candidate_only=_name == "jerk")
