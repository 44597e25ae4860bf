"""The ``none`` generaliser: no generalisation stage."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfdkit.generalisers.base import Generaliser
from lfdkit.registry import GENERALISERS
from lfdkit.types import Demonstration, DemoSet


@GENERALISERS.register("none")
class NoGeneraliser(Generaliser):
    """Skips the stage: the pipeline reports no ``generalisation`` metrics."""

    active = False

    def generalise(
        self,
        trajectory: Demonstration,
        start: np.ndarray,
        goal: np.ndarray,
        via_points: Sequence[np.ndarray] = (),
        demos: DemoSet | None = None,
    ) -> Demonstration:
        return trajectory
