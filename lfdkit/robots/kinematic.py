"""The ``kinematic`` robot: the UR5e's drawing code path with perfect tracking, no simulator.

It maps, checks and times a trajectory exactly as the ``ur5e`` robot does and reports the
commanded path as executed, so pipelines, recordings and reports can be tested in milliseconds.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.registry import ROBOTS
from lfdkit.robots.online import OnlineConfig, ReplanningRobot, Tick


@dataclass(frozen=True)
class KinematicConfig(OnlineConfig):
    pass


@ROBOTS.register("kinematic", KinematicConfig)
class KinematicRobot(ReplanningRobot):
    """An ideal arm in the UR5e's cell: the pen goes exactly where it is commanded (parameters:
    :class:`KinematicConfig`, those of every drawing robot and its online mode)."""

    config: KinematicConfig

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
