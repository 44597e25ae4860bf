"""Representation interface: how demonstrations are stored, resampled and augmented."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from lfdkit.plugin import Plugin
from lfdkit.types import DemoSet


class Representation(Plugin, ABC):
    @abstractmethod
    def fit(self, demos: DemoSet) -> Representation:
        """Fit the representation to each demonstration."""

    @abstractmethod
    def reconstruct(self, n_points: int | None = None) -> DemoSet:
        """The represented demonstrations, resampled to ``n_points`` (``None``: as fitted)."""

    @abstractmethod
    def training_set(self, rng: np.random.Generator) -> DemoSet:
        """Demonstrations for the learner: reconstructions plus any augmented copies."""

    def report(self) -> dict[str, Any]:
        """Scalars for ``metrics.json`` under ``representation``."""
        return {}
