"""The ``mean`` learner: the time-aligned mean of the demonstrations of each class.

This is the reference every learner must beat: it reproduces the average motion, but keeps
all the noise the demonstrations share and has no generalisation of its own. Its checkpoints are
those of every per-label learner (:class:`~lfdkit.learners.per_label.PerLabelLearner`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfdkit.budget import check_memory, trajectory_bytes
from lfdkit.errors import ConfigError
from lfdkit.filters.resample import resample_demo
from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.metrics.trajectory import resample_to
from lfdkit.registry import LEARNERS
from lfdkit.types import DemoSet


@LEARNERS.register("mean")
class MeanLearner(PerLabelLearner):
    """Args: n_points: samples of the learnt mean (``None``: those of each class's first demo)."""

    state_keys = ("mean",)
    architecture = ("n_points",)

    def __init__(self, n_points: int | None = None) -> None:
        super().__init__()
        if n_points is not None and n_points < 2:
            raise ConfigError(f"learner 'mean': n_points must be >= 2, got {n_points}")
        check_memory(trajectory_bytes(n_points or 2), "learner 'mean'", "lower learner.n_points")
        self.n_points = n_points

    def params(self) -> dict[str, Any]:
        return {"n_points": self.n_points}

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        n_points = self.n_points or demos[0].n_points
        aligned = np.stack([resample_demo(d, n_points).positions for d in demos])
        return {"mean": aligned.mean(axis=0), "n_points": np.array(n_points)}

    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        return resample_to(state["mean"], n_points)
