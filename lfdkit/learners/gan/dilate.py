"""DILATE (Le Guen & Thome 2019) for multivariate trajectories, and the jerk penalty (eq. 13-15).

``L_DILATE(x, y) = beta * L_shape + (1 - beta) * L_temporal`` where

* ``L_shape`` is soft-DTW (eq. 14) on the squared Euclidean point costs of ``x`` and ``y``;
* ``L_temporal = <A*_gamma, Omega>`` (eq. 15): the expected soft-DTW alignment ``A*_gamma``
  (the gradient of soft-DTW with respect to the cost matrix) weighted by the temporal penalty
  ``Omega[i, j] = (i / (m - 1) - j / (n - 1))**2``, the squared distance of the two samples'
  normalised times.

Both terms are computed per pair of trajectories, so each sample's temporal term uses its own
alignment. The temporal term's gradient is a Hessian-vector product of soft-DTW, computed exactly
by :mod:`lfdkit.learners.gan.softdtw`.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from lfdkit.learners.gan.softdtw import Backend, soft_dtw_alignment, squared_euclidean_cost


@dataclass(frozen=True)
class DilateTerms:
    """Per-pair values, each ``(batch,)``."""

    loss: torch.Tensor
    shape: torch.Tensor
    temporal: torch.Tensor


def temporal_penalty(
    m: int, n: int, dtype: torch.dtype = torch.float32, device: torch.device | str = "cpu"
) -> torch.Tensor:
    """``Omega`` ``(m, n)``: squared difference of the normalised times of samples ``i``, ``j``."""
    ti = torch.linspace(0.0, 1.0, m, dtype=dtype, device=device)
    tj = torch.linspace(0.0, 1.0, n, dtype=dtype, device=device)
    return (ti[:, None] - tj[None, :]) ** 2


def dilate(
    x: torch.Tensor,
    y: torch.Tensor,
    beta: float = 0.5,
    gamma: float = 0.01,
    backend: Backend = "auto",
) -> DilateTerms:
    """DILATE between trajectories ``x`` ``(batch, m, n_dims)`` and ``y`` ``(batch, n, n_dims)``.

    Args:
        beta: weight of the shape term (``1 - beta`` weighs the temporal term), in [0, 1].
        gamma: soft-min smoothing of soft-DTW, > 0, in squared position units (it must not be
            tiny next to the costs' differences, or the alignment is hard and the temporal
            term has no gradient).

    Returns:
        Per-pair loss, shape and temporal terms; gradients reach ``x`` and ``y``.
    """
    if not 0.0 <= beta <= 1.0:
        raise ValueError(f"DILATE beta must be in [0, 1], got {beta}")
    costs = squared_euclidean_cost(x, y)
    shape, alignment = soft_dtw_alignment(costs, gamma, backend)
    omega = temporal_penalty(x.shape[1], y.shape[1], dtype=costs.dtype, device=costs.device)
    temporal = (alignment * omega).sum(dim=(1, 2))
    return DilateTerms(beta * shape + (1.0 - beta) * temporal, shape, temporal)


def jerk(x: torch.Tensor) -> torch.Tensor:
    """Mean squared jerk ``(batch,)`` of trajectories ``x`` ``(batch, n_points, n_dims)``.

    The third derivative with respect to normalised time (duration taken as 1), by finite
    differences, squared and averaged over the samples: ``~ integral_0^1 |x'''(t)|^2 dt``
    (eq. 13's jerk term), the same quantity as the ``jerk`` metric.
    """
    n_points = x.shape[1]
    if n_points < 4:
        return x.new_zeros(x.shape[0])
    third = torch.diff(x, n=3, dim=1) * float(n_points - 1) ** 3
    return third.pow(2).sum(dim=-1).mean(dim=1)
