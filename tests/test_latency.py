"""The inference path made cheap (issue 11) computes what the plain code computed."""

from __future__ import annotations

import numpy as np
import pytest

from lfdkit.datasets.lasa import LasaDataset
from lfdkit.registry import LEARNERS
from lfdkit.types import DemoSet


@pytest.fixture(scope="module")
def sshape() -> DemoSet:
    return LasaDataset(shape="Sshape").load()


def test_mean_learner_resamples_like_np_interp_and_hands_out_its_own_arrays(sshape) -> None:
    learner = LEARNERS.build("mean", {}).fit(sshape)
    mean = sshape.stack().mean(axis=0)
    old = np.linspace(0.0, 1.0, len(mean))
    for n_points in (2, 7, 1000, len(mean)):
        generated = learner.generate(n_points=n_points)
        new = np.linspace(0.0, 1.0, n_points)
        expected = np.stack([np.interp(new, old, column) for column in mean.T], axis=1)
        np.testing.assert_allclose(generated.positions, expected, rtol=1e-12, atol=1e-9)
        duration = np.mean([d.times[-1] - d.times[0] for d in sshape])
        np.testing.assert_array_equal(generated.times, np.linspace(0.0, duration, n_points))
    generated.positions[:] = 0.0  # the caller's array: the model is untouched
    np.testing.assert_allclose(learner.generate(n_points=len(mean)).positions, mean, atol=1e-9)
    with pytest.raises(ValueError, match="read-only"):
        generated.times[0] = 1.0  # shared by every trajectory of that length
