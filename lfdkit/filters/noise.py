"""Gaussian noise on the training demonstrations (the noisy condition of the paper's Table 1).

The filter is marked ``train_only``: the pipeline applies it when preprocessing the training
demonstrations and skips it for held-out test demonstrations and for the clean references, so
learners see noisy data and are scored against clean data. Put it before any step that rescales
positions (``normalize``) so that ``sigma`` is in the dataset's own units, and after
``resample``, whose interpolation would otherwise lower the noise's standard deviation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.schema import Config, param
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class NoiseConfig(Config):
    sigma: float = param(
        1.0, "standard deviation, in the units of the positions it receives; 0: no noise", ge=0
    )
    seed: int = param(0, "seed of the noise (the same seed gives the same noise on every call)")


@FILTERS.register("noise", NoiseConfig)
class NoiseFilter(Filter):
    """Add i.i.d. Gaussian noise of standard deviation ``sigma`` to every coordinate
    (parameters: :class:`NoiseConfig`)."""

    config: NoiseConfig

    #: The pipeline applies this step to training demonstrations only.
    train_only: bool = True

    def transform(self, demos: DemoSet) -> DemoSet:
        sigma, seed = self.config.sigma, self.config.seed
        if sigma == 0:
            return demos
        rng = np.random.default_rng(seed)
        noisy = [
            d.with_positions(d.positions + rng.normal(0.0, sigma, d.positions.shape)) for d in demos
        ]
        return demos.replace(noisy, noise_sigma=sigma)

    def report(self) -> dict[str, Any]:
        return self.config.to_dict()
