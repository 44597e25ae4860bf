"""The ``kinematic`` robot: the UR5e's drawing code path with perfect tracking, no simulator.

It maps, checks and times a trajectory exactly as the ``ur5e`` robot does and reports the
commanded path as executed, so pipelines, recordings and reports can be tested in milliseconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfdkit.registry import ROBOTS
from lfdkit.robots._drawing import DrawingRobot, Timing


@ROBOTS.register("kinematic")
class KinematicRobot(DrawingRobot):
    """An ideal arm in the UR5e's cell: the pen goes exactly where it is commanded.

    Args: see :class:`lfdkit.robots._drawing.DrawingRobot`.
    """

    def __init__(
        self,
        origin: Sequence[float] = (0.0, 0.0, 0.805),
        orientation_deg: Sequence[float] = (0.0, 0.0, 90.0),
        scale: float = 0.002,
        max_speed: float = 0.08,
        max_acceleration: float = 0.5,
        timing: Timing = "max_speed",
        control_freq: int = 50,
    ) -> None:
        super().__init__(
            origin, orientation_deg, scale, max_speed, max_acceleration, timing, control_freq
        )

    def _track(
        self, times: np.ndarray, commanded: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any]]:
        return commanded.copy(), None, {"duration_s": float(times[-1])}
