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
