"""ProMP generalisation baseline: condition a trajectory distribution on start, goal, via-points.

The prior over ProMP weights (``movement_primitives``) is centred on the trajectory to generalise
(its own regression weights, so the input is the same as the affine generaliser's) with the
covariance of the training demonstrations' weights: the directions in which the demonstrations
vary are the ones the trajectory bends in. An isotropic term ``(prior_std * radius)^2`` (radius:
the trajectory's RMS distance from its centroid) keeps the conditioning well posed where the
demonstrations do not vary (LASA demonstrations all end at the same point); with no demonstrations
it is the whole covariance. The isotropic standard deviation is at least 1% of the largest
standard deviation of the demonstrations' weights, so that conditioning stays well posed when the
demonstrations vary far more than the trajectory is large (a near-constant trajectory): the
library conditions on one point after another, and a covariance spanning many more orders of
magnitude loses the first points (the start, missed by 700 units for a move of 1e5).
The result is the conditioned mean, passing exactly through the new start (phase 0), goal (phase
1) and via-points (at the phases of the nearest points of the start-goal conditioned mean, in
order).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.checkpoints import library_version
from lfdkit.errors import DataError
from lfdkit.generalisers._points import via_point_indices
from lfdkit.generalisers.base import Generaliser
from lfdkit.primitives import (
    LIBRARY,
    PrompConfig,
    phases,
    promp_condition,
    promp_mean,
    promp_weight_distribution,
    promp_weights,
)
from lfdkit.registry import GENERALISERS
from lfdkit.schema import param
from lfdkit.task import Task
from lfdkit.types import Demonstration, DemoSet

#: Smallest isotropic prior variance, relative to the largest variance of the demonstrations'
#: weights (a standard deviation of 1%).
_MIN_ISOTROPIC = 1e-4


@dataclass(frozen=True)
class PrompGeneraliserConfig(PrompConfig):
    prior_std: float = param(
        0.1,
        "isotropic prior standard deviation of the weights, a fraction of the trajectory's "
        "RMS radius",
        gt=0,
    )


@GENERALISERS.register("promp", PrompGeneraliserConfig)
class PrompGeneraliser(Generaliser):
    """Condition a ProMP centred on the trajectory on the new start, goal and via-points
    (parameters: :class:`PrompGeneraliserConfig`)."""

    config: PrompGeneraliserConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self._n_demos = 0

    def _prior(
        self, trajectory: Demonstration, demos: DemoSet | None
    ) -> tuple[np.ndarray, np.ndarray]:
        positions = trajectory.positions
        mean = promp_weights(
            trajectory.times, positions, self.config.n_weights_per_dim, self.config.regularization
        )
        radius = float(np.sqrt(np.mean(np.sum((positions - positions.mean(0)) ** 2, axis=1))))
        variance = (self.config.prior_std * max(radius, 1e-12)) ** 2
        self._n_demos = 0 if demos is None else len(demos)
        spread = np.zeros((len(mean), len(mean)))
        if demos is not None and len(demos) > 1:
            if demos.n_dims != trajectory.n_dims:
                raise DataError(
                    f"generaliser 'promp': demonstrations are {demos.n_dims}D but the trajectory "
                    f"is {trajectory.n_dims}D; pass the demonstrations in dataset units"
                )
            spread = promp_weight_distribution(
                [(d.times, d.positions) for d in demos],
                self.config.n_weights_per_dim,
                self.config.regularization,
            )[1]
            variance = max(variance, _MIN_ISOTROPIC * float(np.linalg.norm(spread, 2)))
        cov = variance * np.eye(len(mean)) + spread
        return mean, cov

    def adapt(
        self, trajectory: Demonstration, task: Task, demos: DemoSet | None = None
    ) -> Demonstration:
        """The conditioned mean trajectory, sampled at ``trajectory``'s time stamps.

        Args:
            trajectory: ``(n_points, n_dims)`` positions, dataset units.
            task: start, goal and via-points (visited in order), dataset units.
            demos: training demonstrations in dataset units (their weight covariance shapes
                the prior; ``None``: isotropic prior only).
        """
        n_dims = trajectory.n_dims
        start, goal, via = task.start, task.goal, task.via_points
        at_phases = phases(trajectory.times)
        mean, cov = self._prior(trajectory, demos)
        mean, cov = promp_condition(
            mean, cov, n_dims, np.array([0.0, 1.0]), np.stack([start, goal])
        )
        if via:
            indices = via_point_indices(promp_mean(mean, n_dims, at_phases), via)
            mean, cov = promp_condition(mean, cov, n_dims, at_phases[indices], np.stack(via))
        return trajectory.with_positions(promp_mean(mean, n_dims, at_phases))

    def report(self) -> dict[str, Any]:
        return {
            "library": library_version(LIBRARY),
            "n_weights_per_dim": self.config.n_weights_per_dim,
            "n_demos": self._n_demos,
        }
