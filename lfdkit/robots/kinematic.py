"""The ``kinematic`` robot: the UR5e's drawing code path with perfect tracking, no simulator.

It maps, checks and times a trajectory exactly as the ``ur5e`` robot does and reports the
commanded path as executed, so pipelines, recordings and reports can be tested in milliseconds.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from lfdkit.registry import ROBOTS
from lfdkit.robots._drawing import Timing
from lfdkit.robots.online import ReplanningRobot
from lfdkit.robots.replan import Tick


@ROBOTS.register("kinematic")
class KinematicRobot(ReplanningRobot):
    """An ideal arm in the UR5e's cell: the pen goes exactly where it is commanded.

    Args: see :class:`lfdkit.robots._drawing.DrawingRobot`; ``replan`` and ``goal_*``: the
    online mode, see :class:`lfdkit.robots.online.ReplanningRobot`.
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
        replan: str = "none",
        goal_motion: str = "none",
        goal_velocity: Sequence[float] = (0.0, 0.0),
        goal_jump_s: float = 1.0,
        goal_offset: Sequence[float] = (0.0, 0.0),
        goal_radius: float = 0.0,
        goal_period_s: float = 2.0,
        predict_goal: bool = False,
    ) -> None:
        super().__init__(
            origin, orientation_deg, scale, max_speed, max_acceleration, timing, control_freq
        )
        self._configure_online(
            replan,
            goal_motion,
            goal_velocity,
            goal_jump_s,
            goal_offset,
            goal_radius,
            goal_period_s,
            predict_goal,
        )

    def _track(
        self, times: np.ndarray, commanded: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any]]:
        return commanded.copy(), None, {"duration_s": float(times[-1])}

    def _track_online(
        self, ticks: Iterator[Tick], static_path: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any], np.ndarray]:
        executed = np.array([tick.command for tick in ticks])
        duration_s = (len(executed) - 1) / self.control_freq
        return executed, None, {"duration_s": duration_s}, executed[-1]
