from __future__ import annotations

import numpy as np
import pytest

from lfdkit.datasets.lasa import SHAPES, LasaDataset
from lfdkit.errors import DataError
from lfdkit.representations.bezier import BezierRepresentation, quadratic_basis
from lfdkit.types import Demonstration, DemoSet

#: Stated fit error of the default composite quadratic: under 0.5 % of the shape's size.
MAX_RELATIVE_RMSE = 0.005


def test_every_lasa_shape_fits_within_the_stated_error() -> None:
    for shape in SHAPES:
        demos = LasaDataset(shape=shape).load()
        bezier = BezierRepresentation().fit(demos)
        size = np.ptp(np.concatenate([d.positions for d in demos]), axis=0).max()
        assert bezier.report()["fit_rmse_max"] < MAX_RELATIVE_RMSE * size, shape


def test_quadratic_segments_follow_eq12_and_join_smoothly() -> None:
    t = np.linspace(0, 1, 7)
    basis = quadratic_basis(t, 1)
    controls = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]])
    # eq. 12: B(t) = (1-t)[(1-t)P0 + tP1] + t[(1-t)P1 + tP2]
    expected = (1 - t)[:, None] * ((1 - t)[:, None] * controls[0] + t[:, None] * controls[1]) + t[
        :, None
    ] * ((1 - t)[:, None] * controls[1] + t[:, None] * controls[2])
    np.testing.assert_allclose(basis @ controls, expected)
    demos = LasaDataset(shape="GShape").load()
    bezier = BezierRepresentation(n_segments=8).fit(demos)
    c = bezier.controls[0]
    for k in range(1, 8):  # C1: the join is the midpoint of its neighbouring controls
        np.testing.assert_allclose(c[2 * k], 0.5 * (c[2 * k - 1] + c[2 * k + 1]), atol=1e-8)


def test_resample_at_any_rate_and_augment() -> None:
    demos = LasaDataset(shape="Angle", demos=[0, 1, 2]).load()
    bezier = BezierRepresentation(n_augment=4).fit(demos)
    assert bezier.reconstruct(57).stack().shape == (3, 57, 2)
    training = bezier.training_set(np.random.default_rng(0))
    again = bezier.training_set(np.random.default_rng(0))
    assert len(training) == 3 * 5 and training.metadata["augmented"] == 12
    np.testing.assert_array_equal(training.stack(), again.stack())
    stack = training.stack()
    assert np.abs(stack[3:] - stack[:3].mean(0)).max() < 15.0  # close to the demos
    assert np.std(stack[3:], axis=0).mean() > 0.1  # yet new
    bernstein = BezierRepresentation(method="bernstein", degree=12).fit(demos)
    assert bernstein.n_controls == 13 and bernstein.report()["fit_rmse_max"] < 2.0


def test_too_few_points_for_the_curve() -> None:
    demo = Demonstration.from_positions(np.random.default_rng(0).normal(size=(20, 2)))
    with pytest.raises(DataError, match="fewer than the 49 control points"):
        BezierRepresentation().fit(DemoSet((demo,)))


def noisy_curves(sigma: float, n_demos: int = 3) -> tuple[np.ndarray, DemoSet]:
    """A known smooth curve (500 samples, about 20 units wide) and noisy copies of it."""
    t = np.linspace(0.0, 1.0, 500)
    curve = np.stack([10 * np.sin(2 * np.pi * t) + 5 * t, 8 * np.cos(3 * np.pi * t)], axis=1)
    rng = np.random.default_rng(1)
    demos = [
        Demonstration(curve + rng.normal(0.0, sigma, curve.shape), t, "curve")
        for _ in range(n_demos)
    ]
    return curve, DemoSet(tuple(demos))


def reconstruction_error(curve: np.ndarray, demos: DemoSet, **params: object) -> float:
    fitted = BezierRepresentation(**params).fit(demos).reconstruct().stack()
    return float(np.sqrt(np.mean((fitted - curve) ** 2)))


@pytest.mark.parametrize("sigma", [0.3, 1.0])
def test_gcv_recovers_a_known_curve_better_than_fixed_smoothing(sigma: float) -> None:
    curve, demos = noisy_curves(sigma)
    chosen = reconstruction_error(curve, demos, smoothing="gcv")
    for fixed in (0.0, 1e-6, 30.0):  # none, light, heavy
        assert chosen < reconstruction_error(curve, demos, smoothing=fixed), fixed
    assert chosen < 0.25 * sigma  # most of the noise is gone


def test_gcv_hardly_smooths_clean_demonstrations() -> None:
    curve, demos = noisy_curves(0.0)
    clean = BezierRepresentation().fit(demos).report()["penalties"]["curve"]
    noisy = BezierRepresentation().fit(noisy_curves(1.0)[1]).report()["penalties"]["curve"]
    assert clean < 0.01 * noisy
    assert reconstruction_error(curve, demos) < 1e-3 * np.ptp(curve)


def test_augmented_copies_keep_the_mean_shape_and_timing() -> None:
    demos = LasaDataset(shape="Sshape", demos=[0, 1, 2, 3, 4]).load()
    for n_augment in (4, 5):
        bezier = BezierRepresentation(n_augment=n_augment).fit(demos)
        training = bezier.training_set(np.random.default_rng(0)).stack()
        reconstructions, copies = training[: len(demos)], training[len(demos) :]
        assert np.std(copies, axis=0).mean() > 0.5  # the copies differ ...
        # ... but only to second order in the warp: their mean is the demonstrations' mean.
        size = np.ptp(reconstructions, axis=1).max()
        offset = np.abs(copies.mean(0) - reconstructions.mean(0)).max()
        assert offset < 0.02 * size
    no_warp = BezierRepresentation(n_augment=4, time_warp=0.0).fit(demos)
    training = no_warp.training_set(np.random.default_rng(0)).stack()
    np.testing.assert_allclose(training[5:].mean(0), training[:5].mean(0), atol=1e-9 * size)


def test_smoothing_must_be_gcv_or_a_number() -> None:
    from lfdkit.errors import ConfigError

    with pytest.raises(ConfigError, match="smoothing must be 'gcv' or a number"):
        BezierRepresentation(smoothing=-1.0)


@pytest.mark.parametrize("method", ["quadratic", "bernstein"])
def test_the_gcv_grid_in_one_eigendecomposition_equals_one_solve_per_penalty(method: str) -> None:
    from lfdkit.representations.bezier import GCV_GRID

    demos = LasaDataset(shape="GShape").load()
    noisy = demos[0].with_positions(
        demos[0].positions + np.random.default_rng(0).normal(0, 1.0, demos[0].positions.shape)
    )
    system = BezierRepresentation(method=method)._system(noisy)
    one_by_one = np.array([system.rss_and_trace(float(lam)) for lam in GCV_GRID])
    rss, trace = system.rss_and_trace_grid(GCV_GRID)
    np.testing.assert_allclose(rss, one_by_one[:, 0], rtol=1e-6)
    np.testing.assert_allclose(trace, one_by_one[:, 1], rtol=1e-6)
