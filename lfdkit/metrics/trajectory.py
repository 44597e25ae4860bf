"""Trajectory metrics.

Every function takes ``candidate`` and ``reference`` as ``(n_points, n_dims)`` arrays in the same
units. Point-wise metrics (MSE, RMSE, DCA, Procrustes) first resample the candidate to the
reference's length, uniformly in sample index (i.e. in normalised time). Alignment metrics
(DTW, Fréchet) compare the curves as they are.

* ``mse``: mean over samples of the squared Euclidean distance.
* ``dtw``: ``sqrt`` of the smallest sum of squared point distances along a monotone alignment
  (the convention of tslearn's ``dtw``).
* ``frechet``: discrete Fréchet distance.
* ``dca``: distance correlation (``dcor``) between the paired samples: 1 for any rotation,
  uniform scaling and translation of the reference, 0 for independent curves.
* ``procrustes``: RMS residual after the best similarity alignment (rotation without
  reflection, uniform scale, translation) of the candidate onto the reference, divided by the
  reference's RMS radius: 0 for a similar shape.
* ``jerk``: mean squared third derivative with respect to normalised time (the trajectory's
  duration taken as 1), ``units^2``.
* ``start_error`` / ``goal_error``: distance between first / last points.
"""

from __future__ import annotations

import numpy as np

from lfdkit.metrics.base import Metric
from lfdkit.registry import METRICS


def resample_to(positions: np.ndarray, n_points: int) -> np.ndarray:
    """``positions`` linearly interpolated at ``n_points`` samples uniform in index."""
    if len(positions) == n_points:
        return positions
    old = np.linspace(0.0, 1.0, len(positions))
    new = np.linspace(0.0, 1.0, n_points)
    return np.stack([np.interp(new, old, positions[:, k]) for k in range(positions.shape[1])], 1)


def mse(candidate: np.ndarray, reference: np.ndarray) -> float:
    aligned = resample_to(candidate, len(reference))
    return float(np.mean(np.sum((aligned - reference) ** 2, axis=1)))


def rmse(candidate: np.ndarray, reference: np.ndarray) -> float:
    return float(np.sqrt(mse(candidate, reference)))


def _squared_costs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.maximum(np.sum(a**2, 1)[:, None] + np.sum(b**2, 1)[None, :] - 2.0 * a @ b.T, 0.0)


def _kernels():
    from lfdkit.metrics import _dp

    return _dp


def dtw(candidate: np.ndarray, reference: np.ndarray) -> float:
    return float(np.sqrt(_kernels().dtw_accumulated(_squared_costs(candidate, reference))))


def frechet(candidate: np.ndarray, reference: np.ndarray) -> float:
    costs = np.sqrt(_squared_costs(candidate, reference))
    return float(_kernels().frechet_accumulated(costs))


def dca(candidate: np.ndarray, reference: np.ndarray) -> float:
    import dcor  # 5 s to import: only when the metric is used

    aligned = resample_to(candidate, len(reference))
    return float(dcor.distance_correlation(aligned, reference))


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
    aligned = similarity_align(resample_to(candidate, len(reference)), reference)
    radius = np.sqrt(np.mean(np.sum((reference - reference.mean(0)) ** 2, axis=1)))
    residual = np.sqrt(np.mean(np.sum((aligned - reference) ** 2, axis=1)))
    return float(residual / radius) if radius > 0 else float(residual)


def jerk(candidate: np.ndarray, reference: np.ndarray | None = None) -> float:
    if len(candidate) < 4:
        return 0.0
    dt = 1.0 / (len(candidate) - 1)
    third = np.diff(candidate, n=3, axis=0) / dt**3
    return float(np.mean(np.sum(third**2, axis=1)))


def start_error(candidate: np.ndarray, reference: np.ndarray) -> float:
    return float(np.linalg.norm(candidate[0] - reference[0]))


def goal_error(candidate: np.ndarray, reference: np.ndarray) -> float:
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


def _register(name: str, function, candidate_only: bool = False) -> None:
    doc = f"The ``{name}`` metric; see :mod:`lfdkit.metrics.trajectory`."
    cls = type(
        f"{name.title().replace('_', '')}Metric",
        (Metric,),
        {
            "__call__": lambda self, candidate, reference: function(candidate, reference),
            "__doc__": doc,
            "__module__": __name__,
            "candidate_only": candidate_only,
        },
    )
    METRICS.register(name)(cls)


for _name, _function in FUNCTIONS.items():
    _register(_name, _function, candidate_only=_name == "jerk")
