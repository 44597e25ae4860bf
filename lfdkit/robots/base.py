"""Robot interface: execute a trajectory and return what was executed."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lfdkit.errors import ConfigError
from lfdkit.plugin import Plugin
from lfdkit.types import Demonstration

if TYPE_CHECKING:
    from lfdkit.generalisers.replan import GoalSource
    from lfdkit.pipeline import RunResult
    from lfdkit.plotting import ViewFrame
    from lfdkit.robots.online import OnlineRecord


@dataclass
class Execution:
    """What a robot did.

    Attributes:
        commanded: ``(n_points, 3)`` commanded end-effector positions, metres, world frame.
        executed: ``(n_points, 3)`` measured end-effector positions at the same instants.
        times: ``(n_points,)`` seconds.
        frames: optional ``(n_frames, height, width, 3)`` uint8 camera frames.
        info: scalars for ``metrics.json`` under ``robot``.
        online: for an online run (``robot.replan``), the goals, plans and re-plan times of
            every tick.
        joints: ``(n_points, n_joints)`` measured joint angles, rad, at the same instants, for
            an arm that has them (the UR5e), with their ``joint_names``.
    """

    commanded: np.ndarray
    executed: np.ndarray
    times: np.ndarray
    frames: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)
    online: OnlineRecord | None = None
    joints: np.ndarray | None = None
    joint_names: list[str] | None = None


class Robot(Plugin, ABC):
    #: False for the ``none`` robot: the pipeline then skips the stage.
    active: bool = True
    #: The execution :meth:`draw_figures` draws (the pipeline's run sets it).
    last_execution: Execution | None = None

    @abstractmethod
    def execute(self, trajectory: Demonstration) -> Execution:
        """Run ``trajectory`` (dataset units) and record the executed path."""

    def place(self, points: np.ndarray, units: str) -> dict[str, Any]:
        """Fit the robot's frame to ``points`` ``(n, n_dims)`` (dataset units): what the run
        will draw, the task's points and the path expected; called before the reach checks.
        Returns what it changed, for ``metrics.json`` (``robot.placement``); the default
        changes nothing."""
        return {}

    def check_reach(self, positions: np.ndarray, units: str) -> np.ndarray | None:
        """Raise :class:`~lfdkit.errors.DataError` if the robot cannot reach ``positions``
        ``(n, n_dims)`` (dataset units); called before training. The default checks nothing."""
        return None

    def score_against(
        self, trajectory: Demonstration, execution: Execution, references: np.ndarray
    ) -> dict[str, float]:
        """Scores of the executed path against the demonstrations ``(k, n, d)`` (dataset
        units), for ``metrics.json`` under ``robot``; the default scores nothing."""
        return {}

    def in_dataset_units(self, world: np.ndarray) -> np.ndarray | None:
        """World positions ``(n, 3)`` m (``Execution.commanded`` / ``executed``) in the
        dataset's frame and units, ``(n, 3)``; ``None`` when the robot has no such map."""
        return None

    def plot(self, execution: Execution, path: Path, frame: ViewFrame | None = None) -> list[Path]:
        """Draw the execution to ``path`` (a .png) and what belongs beside it, paths in
        ``frame`` (the run's other figures' frame; ``None``: the robot's own); the files."""
        return []

    def draw_figures(self, folder: Path, result: RunResult | None = None) -> list[Path]:
        """``robot.png`` (and what :meth:`plot` draws beside it) of :attr:`last_execution`, in
        the frame of the run's other figures (:func:`lfdkit.plotting.view_frame`)."""
        if self.last_execution is None:
            return []
        frame = None
        if result is not None:
            from lfdkit.plotting import view_frame

            frame = view_frame(result)
        return self.plot(self.last_execution, folder / "robot.png", frame)

    def set_goal_source(self, source: GoalSource | None) -> None:
        """Follow a goal that moves during execution (``time_s -> (3,)`` world metres); only
        robots with an online mode can (:class:`lfdkit.robots.online.ReplanningRobot`)."""
        raise ConfigError(
            f"robot '{self.registry_name}' cannot follow a moving goal; use robot=kinematic "
            "or robot=ur5e with robot.replan=affine"
        )
