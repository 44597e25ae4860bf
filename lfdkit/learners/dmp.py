"""Discrete DMP baseline (paper eq. 1) from ``movement_primitives``.

One DMP per label. Each training demonstration is imitated separately; the label's DMP takes the
mean forcing-term weights, the mean start, the mean goal and the mean duration, and is integrated
open loop (4th-order Runge-Kutta) to generate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.learners.base import LearnerConfig
from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.primitives import LIBRARY, DmpConfig, dmp_rollout, dmp_weights
from lfdkit.registry import LEARNERS
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class DmpLearnerConfig(DmpConfig, LearnerConfig):
    pass


@LEARNERS.register("dmp", DmpLearnerConfig)
class DmpLearner(PerLabelLearner):
    """Dynamic movement primitive ``y'' = alpha_y (beta_y (g - y) - y') + f`` (parameters:
    :class:`DmpLearnerConfig`)."""

    config: DmpLearnerConfig

    library = LIBRARY
    state_keys = ("weights", "start", "goal")
    architecture = ("n_weights_per_dim", "alpha_y", "beta_y")

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        weights = [
            dmp_weights(
                d.times,
                d.positions,
                self.config.n_weights_per_dim,
                self.config.alpha_y,
                self.config.beta_y,
                self.config.regularization,
            )
            for d in demos
        ]
        return {
            "weights": np.mean(weights, axis=0),
            "start": np.mean([d.start for d in demos], axis=0),
            "goal": np.mean([d.goal for d in demos], axis=0),
        }

    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        return dmp_rollout(
            state["weights"],
            state["start"],
            state["goal"],
            np.linspace(0.0, float(state["duration"]), n_points),
            self.config.alpha_y,
            self.config.beta_y,
        )

    def report(self) -> dict[str, Any]:
        return {**super().report(), "n_weights_per_dim": self.config.n_weights_per_dim}
