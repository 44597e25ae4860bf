"""ProMP baseline from ``movement_primitives``.

One ProMP per label: each training demonstration (in normalised time) is regressed onto
``n_weights_per_dim`` normalised radial basis functions per dimension; the label's weight
distribution is the mean and covariance of those weights (Paraschos et al. 2013). ``generate``
returns the mean trajectory, ``sample`` draws trajectories from the weight distribution.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.errors import DataError
from lfdkit.learners.base import LearnerConfig
from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.primitives import (
    LIBRARY,
    PrompConfig,
    promp_mean,
    promp_samples,
    promp_weight_distribution,
)
from lfdkit.registry import LEARNERS
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class PrompLearnerConfig(PrompConfig, LearnerConfig):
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

    draws_samples = True

    def sample(
        self, label: str | None = None, n: int = 1, n_points: int | None = None, seed: int = 0
    ) -> np.ndarray:
        """``n`` trajectories ``(n, n_points, n_dims)`` of the weight distribution of ``label``
        (``movement_primitives``' ``sample_trajectories``, seeded by ``seed``)."""
        if n < 1:
            raise DataError(f"learner 'promp': sample needs n >= 1, got {n}")
        label, state = self._state(label)
        n_points = int(state["n_points"]) if n_points is None else int(n_points)
        return promp_samples(
            state["weight_mean"],
            state["weight_cov"],
            int(state["n_dims"]),
            np.linspace(0.0, 1.0, n_points),
            n,
            seed,
        )

    def report(self) -> dict[str, Any]:
        return {**super().report(), "n_weights_per_dim": self.config.n_weights_per_dim}
