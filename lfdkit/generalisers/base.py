"""Generaliser interface: adapt a learned trajectory to a new start, goal and via-points."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np

from lfdkit.plugin import Plugin
from lfdkit.types import Demonstration, DemoSet


class Generaliser(Plugin, ABC):
    """Works in the dataset's own units: ``start``, ``goal`` and ``via_points`` too.

    ``demos`` (dataset units) is there for methods that must learn from the demonstrations
    themselves (a DMP, a ProMP); geometric methods ignore it.
    """

    #: False for the ``none`` generaliser: the pipeline then skips the stage.
    active: bool = True
    #: The trajectory dimensions (dataset space) the method works on; ``None``: any. The
    #: pipeline checks the data against it before anything trains.
    dims: tuple[int, ...] | None = None

    @abstractmethod
    def generalise(
        self,
        trajectory: Demonstration,
        start: np.ndarray,
        goal: np.ndarray,
        via_points: Sequence[np.ndarray] = (),
        demos: DemoSet | None = None,
    ) -> Demonstration:
        """A trajectory from ``start`` to ``goal`` through ``via_points`` with the same shape."""

    def report(self) -> dict[str, Any]:
        return {}
