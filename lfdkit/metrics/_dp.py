"""Numba kernels of the dynamic programmes behind DTW and the discrete Fréchet distance."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def dtw_accumulated(costs: np.ndarray) -> float:
    """Smallest sum of ``costs`` along a monotone path from (0, 0) to (n-1, m-1)."""
    n, m = costs.shape
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            best = min(acc[i - 1, j], acc[i, j - 1], acc[i - 1, j - 1])
            acc[i, j] = costs[i - 1, j - 1] + best
    return acc[n, m]


@numba.njit(cache=True)
def frechet_accumulated(costs: np.ndarray) -> float:
    """Discrete Fréchet distance given point distances ``costs``."""
    n, m = costs.shape
    acc = np.full((n, m), np.inf)
    for i in range(n):
        for j in range(m):
            if i == 0 and j == 0:
                prev = 0.0
            elif i == 0:
                prev = acc[0, j - 1]
            elif j == 0:
                prev = acc[i - 1, 0]
            else:
                prev = min(acc[i - 1, j], acc[i, j - 1], acc[i - 1, j - 1])
            acc[i, j] = max(prev, costs[i, j])
    return acc[n - 1, m - 1]
