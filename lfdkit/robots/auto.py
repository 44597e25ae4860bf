"""The ``auto`` robot: the simulated UR5e when robosuite is installed, else the kinematic robot.

The default run uses it, so ``lfdkit`` works on a machine without the ``sim`` extra and says
in one log line which robot ran. It takes the ``ur5e`` robot's parameters
(its ``AutoConfig`` is ``Ur5eConfig``); the kinematic robot uses those it shares.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lfdkit.registry import ROBOTS
from lfdkit.robots.base import Execution, Robot
from lfdkit.robots.kinematic import KinematicConfig
from lfdkit.robots.ur5e import Ur5eConfig
from lfdkit.types import Demonstration

if TYPE_CHECKING:
    from lfdkit.generalisers.replan import GoalSource
    from lfdkit.plotting import ViewFrame

log = logging.getLogger(__name__)


def simulator_available() -> bool:
    """Whether robosuite and mujoco can be imported (the ``sim`` extra), without importing them."""
    return all(importlib.util.find_spec(name) is not None for name in ("robosuite", "mujoco"))


@dataclass(frozen=True)
class AutoConfig(Ur5eConfig):
    """The ``ur5e`` robot's parameters (the ``kinematic`` robot takes those it shares)."""


@ROBOTS.register("auto", AutoConfig)
class AutoRobot(Robot):
    """The ``ur5e`` robot if the simulator is installed, else ``kinematic``; same parameters.

    Every method of the interface goes to the chosen robot, and so does every other attribute
    (``plane``, ...); ``registry_name`` is the chosen robot's name, so reports say which ran.
    """

    config: AutoConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        chosen = self.config.to_dict()
        if simulator_available():
            self.robot: Robot = ROBOTS.build("ur5e", chosen)
            log.info("robot: the simulated UR5e (robosuite, MuJoCo)")
        else:
            shared = {f.name for f in dataclasses.fields(KinematicConfig)}
            self.robot = ROBOTS.build("kinematic", {k: v for k, v in chosen.items() if k in shared})
            log.warning(
                "robot: robosuite is not installed, so the kinematic robot (perfect tracking, no "
                "simulator) draws instead of the UR5e; pip install -c constraints.txt -e '.[sim]'"
            )
        self.registry_name = self.robot.registry_name

    def execute(self, trajectory: Demonstration) -> Execution:
        return self.robot.execute(trajectory)

    def place(self, points: np.ndarray, units: str) -> dict[str, Any]:
        return self.robot.place(points, units)

    def check_reach(self, positions: np.ndarray, units: str) -> np.ndarray | None:
        return self.robot.check_reach(positions, units)

    def score_against(
        self, trajectory: Demonstration, execution: Execution, references: np.ndarray
    ) -> dict[str, float]:
        return self.robot.score_against(trajectory, execution, references)

    def in_dataset_units(self, world: np.ndarray) -> np.ndarray | None:
        return self.robot.in_dataset_units(world)

    def plot(self, execution: Execution, path: Path, frame: ViewFrame | None = None) -> list[Path]:
        return self.robot.plot(execution, path, frame)

    def set_goal_source(self, source: GoalSource | None) -> None:
        self.robot.set_goal_source(source)

    def set_output_dir(self, folder: Path) -> None:
        self.robot.set_output_dir(folder)

    def __getattr__(self, name: str) -> Any:
        if name == "robot":  # not set yet: building failed part-way
            raise AttributeError(name)
        return getattr(self.robot, name)

    def __setattr__(self, name: str, value: Any) -> None:
        """A parameter set on the auto robot is set on the robot it chose."""
        robot = self.__dict__.get("robot")
        if robot is not None and name in {f.name for f in dataclasses.fields(robot.config)}:
            setattr(robot, name, value)
        else:
            super().__setattr__(name, value)
