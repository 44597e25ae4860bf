"""Discrete DMP baseline (paper eq. 1) from ``movement_primitives``.

One DMP per label. Each training demonstration is imitated separately; the label's DMP takes the
mean forcing-term weights, the mean start, the mean goal and the mean duration, and is integrated
open loop (4th-order Runge-Kutta) to generate.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.primitives import LIBRARY, check_dmp_params, dmp_rollout, dmp_weights
from lfdkit.registry import LEARNERS
from lfdkit.types import DemoSet


@LEARNERS.register("dmp")
class DmpLearner(PerLabelLearner):
    """Dynamic movement primitive ``y'' = alpha_y (beta_y (g - y) - y') + f``.

    Args:
        n_weights_per_dim: radial basis functions of the forcing term ``f`` per dimension.
        alpha_y: gain of the transformation system.
        beta_y: second gain; ``alpha_y / 4`` is critically damped.
        regularization: ridge coefficient of the weight regression (0: least squares).
    """

    library = LIBRARY
    state_keys = ("weights", "start", "goal")
    architecture = ("n_weights_per_dim", "alpha_y", "beta_y")

    def __init__(
        self,
        n_weights_per_dim: int = 30,
        alpha_y: float = 25.0,
        beta_y: float = 6.25,
        regularization: float = 0.0,
    ) -> None:
        super().__init__()
        check_dmp_params("learner", "dmp", n_weights_per_dim, alpha_y, beta_y, regularization)
        self.n_weights_per_dim = n_weights_per_dim
        self.alpha_y, self.beta_y = alpha_y, beta_y
        self.regularization = regularization

    def params(self) -> dict[str, Any]:
        return {
            "n_weights_per_dim": self.n_weights_per_dim,
            "alpha_y": self.alpha_y,
            "beta_y": self.beta_y,
            "regularization": self.regularization,
        }

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        weights = [
            dmp_weights(
                d.times,
                d.positions,
                self.n_weights_per_dim,
                self.alpha_y,
                self.beta_y,
                self.regularization,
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
            self.alpha_y,
            self.beta_y,
        )

    def report(self) -> dict[str, Any]:
        return {**super().report(), "n_weights_per_dim": self.n_weights_per_dim}
