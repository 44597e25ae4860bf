"""Gaussian noise on the training demonstrations (the noisy condition of the paper's Table 1).

The filter is marked ``train_only``: the pipeline applies it when preprocessing the training
demonstrations and skips it for held-out test demonstrations and for the clean references, so
learners see noisy data and are scored against clean data. Put it before any step that rescales
positions (``normalize``) so that ``sigma`` is in the dataset's own units, and after
``resample``, whose interpolation would otherwise lower the noise's standard deviation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfdkit.errors import ConfigError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.types import DemoSet


@FILTERS.register("noise")
class NoiseFilter(Filter):
    """Add i.i.d. Gaussian noise of standard deviation ``sigma`` to every coordinate.

    Args:
        sigma: standard deviation, in the units of the positions it receives (dataset units
            when first in the chain); 0 leaves the demonstrations unchanged.
        seed: seed of the noise; the same seed gives the same noise on every call.
    """

    #: The pipeline applies this step to training demonstrations only.
    train_only: bool = True

    def __init__(self, sigma: float = 1.0, seed: int = 0) -> None:
        if not np.isfinite(sigma) or sigma < 0:
            raise ConfigError(f"filter 'noise': sigma must be a finite number >= 0, got {sigma}")
        self.sigma, self.seed = sigma, seed

    def transform(self, demos: DemoSet) -> DemoSet:
        if self.sigma == 0:
            return demos
        rng = np.random.default_rng(self.seed)
        noisy = [
            d.with_positions(d.positions + rng.normal(0.0, self.sigma, d.positions.shape))
            for d in demos
        ]
        return demos.replace(noisy, noise_sigma=self.sigma)

    def report(self) -> dict[str, Any]:
        return {"sigma": self.sigma, "seed": self.seed}
