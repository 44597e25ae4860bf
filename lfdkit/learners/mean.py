"""The ``mean`` learner: the time-aligned mean of the demonstrations of each class.

This is the reference every learner must beat: it reproduces the average motion, but keeps
all the noise the demonstrations share and has no generalisation of its own. Its checkpoints are
those of every per-label learner (:class:`~lfdkit.learners.per_label.PerLabelLearner`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfdkit.budget import check_memory, trajectory_bytes
from lfdkit.filters.resample import resample_demo
from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.metrics.trajectory import resample_to
from lfdkit.registry import LEARNERS
from lfdkit.schema import Config, param
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class MeanConfig(Config):
    n_points: int | None = param(
        None, "samples of the learnt mean (null: those of each class's first demo)", ge=2
    )

    def check(self) -> None:
        check_memory(
            trajectory_bytes(self.n_points or 2), "learner 'mean'", "lower learner.n_points"
        )


@LEARNERS.register("mean", MeanConfig)
class MeanLearner(PerLabelLearner):
    """The pointwise mean of each class (parameters: :class:`MeanConfig`)."""

    config: MeanConfig
    state_keys = ("mean",)
    architecture = ("n_points",)

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        n_points = self.config.n_points or demos[0].n_points
        aligned = np.stack([resample_demo(d, n_points).positions for d in demos])
        return {"mean": aligned.mean(axis=0), "n_points": np.array(n_points)}

    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        return resample_to(state["mean"], n_points)
