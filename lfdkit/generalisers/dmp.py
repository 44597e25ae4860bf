"""DMP generalisation baseline: a new start and goal through the DMP itself.

The DMP (``movement_primitives``, paper eq. 1) imitates the trajectory to generalise, the same
input the affine generaliser gets, then integrates open loop from the new start towards the new
goal. A DMP cannot be told to pass through intermediate points, so via-points are refused.
The rollout integrates on a grid of its own, at least ``4 * (alpha_y + beta_y)`` steps, and is
sampled at the trajectory's time stamps (:func:`lfdkit.primitives.dmp_rollout`), so
trajectories of a few points stay stable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lfdkit.checkpoints import library_version
from lfdkit.generalisers.base import Generaliser
from lfdkit.primitives import LIBRARY, DmpConfig, dmp_rollout, dmp_weights
from lfdkit.registry import GENERALISERS
from lfdkit.schema import param
from lfdkit.task import Task
from lfdkit.types import Demonstration, DemoSet


@dataclass(frozen=True)
class DmpGeneraliserConfig(DmpConfig):
    smooth_scaling: bool = param(
        False,
        "the library's variant that scales the trajectory smoothly towards a moved goal "
        "(Pastor et al. 2009) instead of the plain eq. 1",
    )


@GENERALISERS.register("dmp", DmpGeneraliserConfig)
class DmpGeneraliser(Generaliser):
    """Fit a DMP to the trajectory and roll it out to the new start and goal (parameters:
    :class:`DmpGeneraliserConfig`)."""

    config: DmpGeneraliserConfig

    takes_via_points = False

    def adapt(
        self, trajectory: Demonstration, task: Task, demos: DemoSet | None = None
    ) -> Demonstration:
        """``trajectory``'s DMP integrated from ``task.start`` to ``task.goal`` (dataset
        units; ``demos`` unused: the DMP imitates ``trajectory``)."""
        weights = dmp_weights(
            trajectory.times,
            trajectory.positions,
            self.config.n_weights_per_dim,
            self.config.alpha_y,
            self.config.beta_y,
            self.config.regularization,
            self.config.smooth_scaling,
        )
        positions = dmp_rollout(
            weights,
            task.start,
            task.goal,
            trajectory.times,
            self.config.alpha_y,
            self.config.beta_y,
            self.config.smooth_scaling,
        )
        return trajectory.with_positions(positions)

    def report(self) -> dict[str, Any]:
        return {
            "library": library_version(LIBRARY),
            "n_weights_per_dim": self.config.n_weights_per_dim,
        }
