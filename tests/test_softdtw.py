"""soft-DTW, its expected alignment, the Hessian-vector product and DILATE.

References: brute-force enumeration of every alignment path on tiny sequences, hard DTW (the
``dtw`` metric) as gamma -> 0, finite differences (``torch.autograd.gradcheck``, float64), and
the two backends (numba kernel, torch anti-diagonal sweeps, on CPU tensors) against each other.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdkit.learners.gan import softdtw_numba
from lfdkit.learners.gan.dilate import dilate, jerk, temporal_penalty
from lfdkit.learners.gan.softdtw import soft_dtw, soft_dtw_alignment, squared_euclidean_cost
from lfdkit.metrics.trajectory import dtw

BACKENDS = ["numba", "torch"]


def alignment_paths(m: int, n: int) -> list[list[tuple[int, int]]]:
    """Every monotone path from (0, 0) to (m-1, n-1) with steps (1,0), (0,1), (1,1)."""
    if (m, n) == (1, 1):
        return [[(0, 0)]]
    paths = []
    for di, dj in ((1, 0), (0, 1), (1, 1)):
        if m - di >= 1 and n - dj >= 1:
            paths += [p + [(m - 1, n - 1)] for p in alignment_paths(m - di, n - dj)]
    return paths


def brute_force(cost: np.ndarray, gamma: float) -> tuple[float, np.ndarray]:
    """Eq. 14 summed over all paths, and the expected alignment (path probabilities)."""
    paths = alignment_paths(*cost.shape)
    totals = np.array([sum(cost[i, j] for i, j in p) for p in paths])
    weights = np.exp(-(totals - totals.min()) / gamma)
    value = totals.min() - gamma * math.log(weights.sum())
    expected = np.zeros_like(cost)
    for path, w in zip(paths, weights / weights.sum(), strict=True):
        for i, j in path:
            expected[i, j] += w
    return value, expected


def test_path_count_is_the_delannoy_number() -> None:
    assert len(alignment_paths(3, 3)) == 13  # Delannoy D(2, 2)
    assert len(alignment_paths(4, 5)) == 129  # Delannoy D(3, 4)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("shape", [(1, 1), (1, 4), (3, 3), (4, 2), (4, 5)])
def test_matches_brute_force_enumeration(backend: str, shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(7)
    costs = rng.uniform(0.0, 2.0, (3, *shape))
    value, expected = soft_dtw_alignment(torch.tensor(costs), 0.3, backend)
    for b in range(3):
        want_value, want_expected = brute_force(costs[b], 0.3)
        assert value[b].item() == pytest.approx(want_value, abs=1e-12)
        np.testing.assert_allclose(expected[b].numpy(), want_expected, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_tends_to_hard_dtw_as_gamma_vanishes(backend: str, rng: np.random.Generator) -> None:
    x = np.cumsum(rng.normal(size=(30, 2)), axis=0)
    y = np.cumsum(rng.normal(size=(24, 2)), axis=0)
    hard = dtw(x, y) ** 2  # the metric is the square root of the best path's summed costs
    costs = squared_euclidean_cost(torch.tensor(x)[None], torch.tensor(y)[None])
    n_paths_log = math.log(3.0) * (30 + 24)  # log of an upper bound on the number of paths
    for gamma in (1.0, 0.1, 0.01, 1e-4):
        soft = soft_dtw(costs, gamma, backend).item()
        # softmin <= min, and the gap is at most gamma * log(number of paths)
        assert hard - gamma * n_paths_log - 1e-9 <= soft <= hard + 1e-9
    assert soft == pytest.approx(hard, rel=1e-6)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("shape", [(2, 4, 5), (3, 5, 3), (1, 1, 4), (2, 6, 6)])
def test_gradients_of_value_and_alignment(backend: str, shape: tuple[int, ...]) -> None:
    """gradcheck covers both outputs: d value / d D = E, and the vector-Jacobian product of E
    (the Hessian-vector product that trains DILATE's temporal term)."""
    torch.manual_seed(0)
    costs = torch.rand(*shape, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda d: soft_dtw_alignment(d, 0.4, backend), (costs,))
    value, expected = soft_dtw_alignment(costs, 0.4, backend)
    (grad,) = torch.autograd.grad(value.sum(), costs)
    torch.testing.assert_close(grad, expected)


@pytest.mark.parametrize("backend", BACKENDS)
def test_dilate_gradient_reaches_the_points(backend: str) -> None:
    torch.manual_seed(1)
    x = torch.randn(2, 5, 2, dtype=torch.float64, requires_grad=True)
    y = torch.randn(2, 6, 2, dtype=torch.float64)
    assert torch.autograd.gradcheck(lambda a: dilate(a, y, 0.3, 0.5, backend).loss, (x,))


@settings(max_examples=25, deadline=None)
@given(
    batch=st.integers(1, 37),
    m=st.integers(1, 12),
    n=st.integers(1, 12),
    gamma=st.sampled_from([0.01, 0.1, 1.0]),
)
def test_backends_agree(batch: int, m: int, n: int, gamma: float) -> None:
    generator = torch.Generator().manual_seed(batch * 1000 + m * 10 + n)
    costs = torch.rand(batch, m, n, dtype=torch.float64, generator=generator)
    direction = torch.randn(batch, m, n, dtype=torch.float64, generator=generator)
    results = []
    for backend in BACKENDS:
        d = costs.clone().requires_grad_(True)
        value, expected = soft_dtw_alignment(d, gamma, backend)
        (hvp,) = torch.autograd.grad((expected * direction).sum(), d)
        results.append((value, expected, hvp))
    for first, second in zip(*results, strict=True):
        torch.testing.assert_close(first, second, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_value_alone_equals_value_with_alignment(backend: str, rng: np.random.Generator) -> None:
    costs = torch.tensor(rng.uniform(size=(6, 9, 7)))
    alone = soft_dtw(costs, 0.2, backend)  # no gradient wanted: the alignment is skipped
    torch.testing.assert_close(alone, soft_dtw_alignment(costs, 0.2, backend)[0], rtol=0, atol=0)


def test_float32_keeps_its_dtype_and_matches_float64() -> None:
    torch.manual_seed(2)
    costs = torch.rand(64, 40, 40, dtype=torch.float64)
    value64, expected64 = soft_dtw_alignment(costs, 0.05)
    value32, expected32 = soft_dtw_alignment(costs.float(), 0.05)
    assert value32.dtype == expected32.dtype == torch.float32
    torch.testing.assert_close(value32.double(), value64, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(expected32.double(), expected64, rtol=1e-4, atol=1e-5)


def test_alignment_is_a_distribution_over_paths(rng: np.random.Generator) -> None:
    costs = torch.tensor(rng.uniform(size=(5, 17, 11)))
    _, expected = soft_dtw_alignment(costs, 0.2)
    assert torch.all(expected >= 0) and torch.all(expected <= 1 + 1e-12)
    torch.testing.assert_close(expected[:, 0, 0], torch.ones(5, dtype=torch.float64))
    torch.testing.assert_close(expected[:, -1, -1], torch.ones(5, dtype=torch.float64))
    # Each path visits every row at least once: row sums are >= 1.
    assert torch.all(expected.sum(dim=2) >= 1 - 1e-9)


def test_numba_kernels_work_with_every_chunking(rng: np.random.Generator) -> None:
    costs = rng.uniform(size=(13, 9, 14))
    reference = softdtw_numba.forward(costs, 0.1, 13, True)
    for lanes in (1, 4, 5, 16):
        value, _, _, expected = softdtw_numba.forward(costs, 0.1, lanes, True)
        np.testing.assert_array_equal(value, reference[0])
        np.testing.assert_array_equal(expected, reference[3])


def test_polynomial_exp_and_log_are_accurate() -> None:
    xs = -np.concatenate([np.linspace(0.0, 699.0, 20001), np.geomspace(1e-12, 1.0, 500)])
    exps = np.array([softdtw_numba._exp_nonpositive(x) for x in xs])
    np.testing.assert_allclose(exps, np.exp(xs), rtol=2e-15)
    assert softdtw_numba._exp_nonpositive(-np.inf) == 0.0
    ts = np.linspace(1.0, 3.0, 20001)
    logs = np.array([softdtw_numba._log_1_to_3(t) for t in ts])
    np.testing.assert_allclose(logs, np.log(ts), rtol=0, atol=1e-15)


def test_bad_input_is_refused() -> None:
    with pytest.raises(ValueError, match="gamma"):
        soft_dtw(torch.rand(1, 3, 3), 0.0)
    with pytest.raises(ValueError, match="batch, m, n"):
        soft_dtw(torch.rand(3, 3), 0.1)
    with pytest.raises(ValueError, match="backend"):
        soft_dtw(torch.rand(1, 3, 3), 0.1, "cuda")  # type: ignore[arg-type]


def test_temporal_penalty_and_dilate_terms() -> None:
    omega = temporal_penalty(3, 5, dtype=torch.float64)
    torch.testing.assert_close(omega[2, 0], torch.tensor(1.0, dtype=torch.float64))
    torch.testing.assert_close(omega[1, 2], torch.tensor(0.0, dtype=torch.float64))
    t = torch.linspace(0, 1, 40, dtype=torch.float64)
    x = torch.stack([torch.cos(3 * t), torch.sin(3 * t)], dim=1)[None]
    same = dilate(x, x, beta=0.5, gamma=1e-4)
    # A curve matched with itself: the alignment is the diagonal, where Omega is 0.
    assert same.temporal.item() == pytest.approx(0.0, abs=1e-9)
    late = torch.cat([x[:, :1].expand(1, 10, 2), x[:, :-10]], dim=1)  # the same curve, delayed
    shifted = dilate(late, x, beta=0.5, gamma=1e-4)
    # Delayed by 10 of 39 steps: the ~30 matched pairs are 10/39 apart in normalised time.
    assert shifted.temporal.item() == pytest.approx(30 * (10 / 39) ** 2, rel=0.25)
    torch.testing.assert_close(shifted.loss, 0.5 * shifted.shape + 0.5 * shifted.temporal)


def test_jerk_of_a_cubic_is_its_constant_third_derivative() -> None:
    t = torch.linspace(0.0, 1.0, 50, dtype=torch.float64)
    x = torch.stack([2.0 * t**3, t], dim=1)[None]  # x''' = (12, 0)
    assert jerk(x).item() == pytest.approx(144.0, rel=1e-9)
