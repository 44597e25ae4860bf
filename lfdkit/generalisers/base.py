"""Generaliser interface: adapt a learned trajectory to a new start, goal and via-points."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

from lfdkit.errors import ConfigError
from lfdkit.generalisers._points import check_point, check_via_points
from lfdkit.plugin import Plugin
from lfdkit.task import Task
from lfdkit.types import Demonstration, DemoSet


class Generaliser(Plugin, ABC):
    """Works in the dataset's own units: the :class:`~lfdkit.task.Task`'s points too.

    A generaliser implements :meth:`adapt`; :meth:`generalise` checks the task against the
    trajectory once (its dimensions, NaN, repeated anchors, via-points the method cannot take)
    and calls it, so every generaliser refuses a bad task with the same one-line message.
    ``demos`` (dataset units) is there for methods that must learn from the demonstrations
    themselves (a DMP, a ProMP); geometric methods ignore it.
    """

    #: False for the ``none`` generaliser: the pipeline then skips the stage.
    active: bool = True
    #: The trajectory dimensions (dataset space) the method works on; ``None``: any. The
    #: pipeline checks the data against it before anything trains.
    dims: tuple[int, ...] | None = None
    #: Whether the method can pass through via-points (a DMP only takes a start and a goal).
    takes_via_points: bool = True

    def generalise(
        self, trajectory: Demonstration, task: Task, demos: DemoSet | None = None
    ) -> Demonstration:
        """``trajectory`` from ``task.start`` to ``task.goal`` through ``task.via_points``
        with the same shape (:meth:`adapt`, after :meth:`check_task`)."""
        if not self.active:
            return trajectory
        return self.adapt(trajectory, self.check_task(task, trajectory.n_dims), demos)

    def check_task(self, task: Task, n_dims: int) -> Task:
        """``task`` with its points as finite ``(n_dims,)`` float arrays; a point of other
        dimensions, NaN, two equal consecutive anchors, or via-points given to a method that
        cannot pass through them raise a :class:`ConfigError` naming the generaliser."""
        name = self.registry_name or type(self).__name__
        start = check_point(name, "start", task.start, n_dims)
        goal = check_point(name, "goal", task.goal, n_dims)
        if len(task.via_points) and not self.takes_via_points:
            raise ConfigError(
                f"generaliser '{name}' cannot pass through via-points (it only takes a start "
                "and a goal); set task.via_points=[] or use generaliser=affine or promp"
            )
        via = check_via_points(name, task.via_points, n_dims, start, goal)
        return Task(start, goal, via, task.derived)

    @abstractmethod
    def adapt(
        self, trajectory: Demonstration, task: Task, demos: DemoSet | None = None
    ) -> Demonstration:
        """The generalised trajectory; ``task`` is checked against ``trajectory``
        (:meth:`check_task`)."""

    def report(self) -> dict[str, Any]:
        return {}
