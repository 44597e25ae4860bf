"""Robot interface: execute a trajectory and return what was executed."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfdkit.types import Demonstration


@dataclass
class Execution:
    """What a robot did.

    Attributes:
        commanded: ``(n_points, 3)`` commanded end-effector positions, metres, world frame.
        executed: ``(n_points, 3)`` measured end-effector positions at the same instants.
        times: ``(n_points,)`` seconds.
        frames: optional ``(n_frames, height, width, 3)`` uint8 camera frames.
        info: scalars for ``metrics.json`` under ``robot``.
    """

    commanded: np.ndarray
    executed: np.ndarray
    times: np.ndarray
    frames: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)


class Robot(ABC):
    registry_name: str = ""
    #: False for the ``none`` robot: the pipeline then skips the stage.
    active: bool = True

    @abstractmethod
    def execute(self, trajectory: Demonstration) -> Execution:
        """Run ``trajectory`` (dataset units) and record the executed path."""
