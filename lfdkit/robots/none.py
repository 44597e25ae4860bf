"""The ``none`` robot: nothing is executed."""

from __future__ import annotations

import numpy as np

from lfdkit.registry import ROBOTS
from lfdkit.robots.base import Execution, Robot
from lfdkit.types import Demonstration


@ROBOTS.register("none")
class NoRobot(Robot):
    """Skips the stage: the pipeline reports no ``robot`` metrics."""

    active = False

    def execute(self, trajectory: Demonstration) -> Execution:
        empty = np.zeros((0, 3))
        return Execution(empty, empty, np.zeros(0))
