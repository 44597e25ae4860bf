"""The ``auto`` robot: the simulated UR5e when robosuite is installed, else the kinematic robot.

The default run uses it, so ``lfdkit`` works on a machine without the ``sim`` extra and says
in one log line which robot ran. It takes the ``ur5e`` robot's parameters
(``conf/robot/auto.yaml`` includes ``ur5e.yaml``); the kinematic robot uses those it shares.
"""

from __future__ import annotations

import importlib.util
import inspect
import logging
from typing import TYPE_CHECKING, Any

from lfdkit.registry import ROBOTS
from lfdkit.robots.base import Execution, Robot
from lfdkit.types import Demonstration

if TYPE_CHECKING:
    from lfdkit.robots.replan import GoalSource

log = logging.getLogger(__name__)


def simulator_available() -> bool:
    """Whether robosuite and mujoco can be imported (the ``sim`` extra), without importing them."""
    return all(importlib.util.find_spec(name) is not None for name in ("robosuite", "mujoco"))


@ROBOTS.register("auto")
class AutoRobot(Robot):
    """The ``ur5e`` robot if the simulator is installed, else ``kinematic``; same parameters.

    Every attribute that is not defined here (``plane``, ``score_against``, ``plot``, ...) is
    the chosen robot's; ``registry_name`` is the chosen robot's name, so reports say which ran.
    """

    def __init__(self, **params: Any) -> None:
        if simulator_available():
            self.robot: Robot = ROBOTS.build("ur5e", params)
            log.info("robot: the simulated UR5e (robosuite, MuJoCo)")
        else:
            shared = inspect.signature(ROBOTS.get("kinematic").__init__).parameters
            self.robot = ROBOTS.build("kinematic", {k: v for k, v in params.items() if k in shared})
            log.warning(
                "robot: robosuite is not installed, so the kinematic robot (perfect tracking, no "
                "simulator) draws instead of the UR5e; pip install -c constraints.txt -e '.[sim]'"
            )
        self.registry_name = self.robot.registry_name

    def execute(self, trajectory: Demonstration) -> Execution:
        return self.robot.execute(trajectory)

    def set_goal_source(self, source: GoalSource | None) -> None:
        self.robot.set_goal_source(source)

    def __getattr__(self, name: str) -> Any:
        if name == "robot":  # not set yet: building failed part-way
            raise AttributeError(name)
        return getattr(self.robot, name)
