from __future__ import annotations

import itertools

import numpy as np
import pytest

from lfdkit.metrics import trajectory as m
from lfdkit.registry import METRICS


def rotation(angle: float) -> np.ndarray:
    return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])


@pytest.fixture
def curve() -> np.ndarray:
    t = np.linspace(0, 1, 150)
    return np.column_stack([np.sin(3 * t) + t, np.cos(5 * t) * t])


def test_dca_and_procrustes_of_a_similarity_transform(curve) -> None:
    moved = 3.5 * curve @ rotation(1.1).T + [4.0, -2.0]
    assert m.dca(moved, curve) == pytest.approx(1.0, abs=1e-9)
    assert m.procrustes(moved, curve) == pytest.approx(0.0, abs=1e-9)
    sheared = curve @ np.array([[1.0, 0.8], [0.0, 1.0]]).T
    assert m.procrustes(sheared, curve) > 0.1
    mirrored = curve * [-1.0, 1.0]
    assert m.procrustes(mirrored, curve) > 0.1  # a reflection is not a similarity here
    noise = np.random.default_rng(0).normal(size=curve.shape)
    assert m.dca(noise, curve) < 0.4


def brute_force_dtw(a: np.ndarray, b: np.ndarray) -> float:
    best = np.inf
    n, m_ = len(a), len(b)

    def walk(i, j, cost):
        nonlocal best
        cost += float(np.sum((a[i] - b[j]) ** 2))
        if (i, j) == (n - 1, m_ - 1):
            best = min(best, cost)
            return
        for di, dj in ((1, 0), (0, 1), (1, 1)):
            if i + di < n and j + dj < m_:
                walk(i + di, j + dj, cost)

    walk(0, 0, 0.0)
    return float(np.sqrt(best))


def test_dtw_and_frechet_against_brute_force(rng) -> None:
    a, b = rng.normal(size=(5, 2)), rng.normal(size=(4, 2))
    assert m.dtw(a, b) == pytest.approx(brute_force_dtw(a, b))
    # Fréchet: min over couplings of the max distance, by enumeration of monotone couplings.
    distances = np.linalg.norm(a[:, None] - b[None], axis=2)
    best = np.inf
    for steps in itertools.product(((1, 0), (0, 1), (1, 1)), repeat=7):
        i = j = 0
        worst = distances[0, 0]
        for di, dj in steps:
            if (i, j) == (4, 3):
                break
            i, j = min(i + di, 4), min(j + dj, 3)
            worst = max(worst, distances[i, j])
        if (i, j) == (4, 3):
            best = min(best, worst)
    assert m.frechet(a, b) == pytest.approx(best)


def test_pointwise_metrics(curve) -> None:
    shifted = curve + [3.0, 4.0]
    assert m.mse(shifted, curve) == pytest.approx(25.0)
    assert m.rmse(shifted, curve) == pytest.approx(5.0)
    assert m.start_error(shifted, curve) == pytest.approx(5.0)
    assert m.goal_error(shifted, curve) == pytest.approx(5.0)
    assert m.mse(m.resample_to(curve, 999), curve) < 1e-6
    t = np.linspace(0, 1, 101)[:, None]
    assert m.jerk(np.hstack([t**3, 2 * t**3])) == pytest.approx(36.0 * 5, rel=1e-6)


def test_every_metric_is_registered(curve) -> None:
    for name in m.FUNCTIONS:
        value = METRICS.build(name)(curve + 0.1, curve)
        assert np.isfinite(value)


@pytest.mark.slow  # dcor's import compiles numba kernels (20-30 s on these machines)
def test_dca_equals_dcor_reference() -> None:
    dcor = pytest.importorskip("dcor")
    rng = np.random.default_rng(3)
    for n_points, n_dims in [(2, 1), (7, 2), (200, 2), (300, 3)]:
        x = rng.normal(size=(n_points, n_dims))
        y = np.tanh(x @ rng.normal(size=(n_dims, n_dims))) + 0.3 * rng.normal(size=x.shape)
        assert m.dca(x, y) == pytest.approx(dcor.distance_correlation(x, y), abs=1e-12)
    assert m.dca(np.ones((5, 2)), rng.normal(size=(5, 2))) == 0.0
