"""Filter interface: one chainable preprocessing step.

A filter is fitted on the training demonstrations, transforms them, and can map single
trajectories forwards (dataset units -> processed space) and back (processed space -> dataset
units). Steps that only clean or resample data map positions identically; a projection keeps
what it needs to lift results back (the SVD plane's basis), a normalisation its offset and scale.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from lfdkit.plugin import Plugin
from lfdkit.types import DemoSet


class Filter(Plugin, ABC):
    #: Applied to the training demonstrations only, never to references or trajectories
    #: mapped forwards (the ``noise`` filter).
    train_only: bool = False

    def fit(self, demos: DemoSet) -> Filter:
        """Learn parameters from ``demos`` (default: nothing to learn)."""
        return self

    @abstractmethod
    def transform(self, demos: DemoSet) -> DemoSet:
        """Apply the step to every demonstration."""

    def fit_transform(self, demos: DemoSet) -> DemoSet:
        return self.fit(demos).transform(demos)

    def forward(self, positions: np.ndarray) -> np.ndarray:
        """Map one ``(n_points, n_dims)`` array into this step's output space."""
        return positions

    def inverse(self, positions: np.ndarray) -> np.ndarray:
        """Map one ``(n_points, n_dims)`` array from this step's output space back."""
        return positions

    def report(self) -> dict[str, Any]:
        """Scalars for ``metrics.json`` under ``preprocess.<step>``."""
        return {}

    def figure_data(self) -> dict[str, Any]:
        """What the run's figures draw of this step's fit, by kind (``clipped``: per training
        demonstration, the distance each point was moved, 0 where it was kept; ``plane``: the
        fitted plane's ``centre``, ``basis`` and ``residual_rms``); none by default."""
        return {}

    def state(self) -> dict[str, np.ndarray]:
        """Fitted parameters as arrays, enough to rebuild ``forward``/``inverse`` without data."""
        return {}

    def load_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore what :meth:`state` returned (default: nothing to restore)."""
        return None
