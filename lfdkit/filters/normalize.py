"""Invertible normalisation of positions, fitted on the training demonstrations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.schema import Config, param
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class NormalizeConfig(Config):
    mode: Literal["minmax", "zscore"] = param(
        "minmax",
        "minmax: one scale for all axes (the largest half-range becomes 1, shapes keep their "
        "aspect ratio); zscore: per-axis mean 0 and standard deviation 1",
    )


@FILTERS.register("normalize", NormalizeConfig)
class NormalizeFilter(Filter):
    """Centre and scale positions (parameters: :class:`NormalizeConfig`)."""

    config: NormalizeConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self.centre = np.zeros(1)
        self.scale = np.ones(1)

    def fit(self, demos: DemoSet) -> NormalizeFilter:
        points = np.concatenate([d.positions for d in demos])
        if self.config.mode == "minmax":
            low, high = points.min(axis=0), points.max(axis=0)
            self.centre = 0.5 * (low + high)
            self.scale = np.full(points.shape[1], max(0.5 * float(np.max(high - low)), 1e-12))
        else:
            self.centre = points.mean(axis=0)
            self.scale = np.maximum(points.std(axis=0), 1e-12)
        return self

    def transform(self, demos: DemoSet) -> DemoSet:
        return demos.replace([d.with_positions(self.forward(d.positions)) for d in demos])

    def forward(self, positions: np.ndarray) -> np.ndarray:
        return (positions - self.centre) / self.scale

    def inverse(self, positions: np.ndarray) -> np.ndarray:
        return positions * self.scale + self.centre

    def report(self) -> dict[str, Any]:
        return {"centre": self.centre.tolist(), "scale": self.scale.tolist()}

    def state(self) -> dict[str, np.ndarray]:
        return {"centre": self.centre, "scale": self.scale}

    def load_state(self, state: dict[str, np.ndarray]) -> None:
        self.centre, self.scale = state["centre"], state["scale"]
