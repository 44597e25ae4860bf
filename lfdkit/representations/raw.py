"""The identity representation: demonstrations passed on as they are."""

from __future__ import annotations

from typing import Any

import numpy as np

from lfdkit.filters.resample import resample_demo
from lfdkit.registry import REPRESENTATIONS
from lfdkit.representations.base import Representation
from lfdkit.types import DemoSet


@REPRESENTATIONS.register("raw")
class RawRepresentation(Representation):
    """Keeps the demonstrations; ``reconstruct`` resamples them uniformly in time."""

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self.demos: DemoSet | None = None

    def fit(self, demos: DemoSet) -> RawRepresentation:
        self.demos = demos
        return self

    def reconstruct(self, n_points: int | None = None) -> DemoSet:
        assert self.demos is not None, "call fit() first"
        if n_points is None:
            return self.demos
        return self.demos.replace([resample_demo(d, n_points) for d in self.demos])

    def training_set(self, rng: np.random.Generator) -> DemoSet:
        return self.reconstruct()
