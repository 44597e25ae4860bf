"""ProMP baseline from ``movement_primitives``.

One ProMP per label: each training demonstration (in normalised time) is regressed onto
``n_weights_per_dim`` normalised radial basis functions per dimension; the label's weight
distribution is the mean and covariance of those weights (Paraschos et al. 2013). ``generate``
returns the mean trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.primitives import LIBRARY, PrompConfig, promp_mean, promp_weight_distribution
from lfdkit.registry import LEARNERS
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class PrompLearnerConfig(PrompConfig):
    pass


@LEARNERS.register("promp", PrompLearnerConfig)
class PrompLearner(PerLabelLearner):
    """Probabilistic movement primitive; generates the mean of the weight distribution
    (parameters: :class:`PrompLearnerConfig`)."""

    config: PrompLearnerConfig

    library = LIBRARY
    state_keys = ("weight_mean", "weight_cov", "n_dims")
    architecture = ("n_weights_per_dim",)

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        mean, cov = promp_weight_distribution(
            [(d.times, d.positions) for d in demos],
            self.config.n_weights_per_dim,
            self.config.regularization,
        )
        return {"weight_mean": mean, "weight_cov": cov, "n_dims": np.array(demos.n_dims)}

    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        return promp_mean(state["weight_mean"], int(state["n_dims"]), np.linspace(0, 1, n_points))

    def report(self) -> dict[str, Any]:
        return {**super().report(), "n_weights_per_dim": self.config.n_weights_per_dim}
