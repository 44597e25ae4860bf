"""Generaliser interface: adapt a learned trajectory to a new start, goal and via-points.

A trajectory's channels (:mod:`lfdkit.channels`) come through :meth:`Generaliser.generalise`
index-aligned. Its orientations turn, in the world frame (``q' = R(t) q``), by one rule:

* the task gives ``start_orientation`` and ``goal_orientation``: ``R(t)`` runs by slerp, in the
  trajectory's normalised time, from ``R_start = q'_start q_start^-1`` to
  ``R_goal = q'_goal q_goal^-1`` (``q_start``, ``q_goal``: the trajectory's first and last
  orientations), so the trajectory begins and ends at the task's orientations; a copy of the
  trajectory turned by one rotation is turned back exactly;
* it gives none: ``R(t)`` is the rotation of the positions' map (:meth:`Generaliser.turns`: the
  affine generaliser's is the rotation part of each piece's linear map, by polar decomposition,
  in 3D; the identity in 2D and for the DMP and ProMP generalisers).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

import numpy as np

from lfdkit.channels import at_times, rotations, turn
from lfdkit.errors import ConfigError
from lfdkit.generalisers._points import check_point, check_via_points
from lfdkit.plugin import Plugin
from lfdkit.task import Task
from lfdkit.types import Demonstration, DemoSet

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation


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
        checked = self.check_task(task, trajectory.n_dims)
        generalised = self.adapt(trajectory, checked, demos)
        if not trajectory.channels and checked.start_orientation is None:
            return generalised
        return self._carry_channels(generalised, trajectory, checked)

    def _carry_channels(
        self, generalised: Demonstration, trajectory: Demonstration, task: Task
    ) -> Demonstration:
        """``generalised`` with ``trajectory``'s channels, its orientations turned (module
        docstring)."""
        name = self.registry_name or type(self).__name__
        if task.start_orientation is not None and trajectory.orientations is None:
            raise ConfigError(
                f"generaliser '{name}': the task gives orientations but the trajectory carries "
                "none; drop task.start_orientation and task.goal_orientation"
            )
        channels = trajectory.channels
        if generalised.n_points != trajectory.n_points:
            phase = np.linspace(trajectory.times[0], trajectory.times[-1], generalised.n_points)
            channels = at_times(trajectory, phase)
        quats = channels.get("orientations")
        if quats is not None:
            by = self._task_turns(quats, generalised.times, task)
            if by is None:
                by = self.turns(generalised.n_points)
            if by is not None:
                channels["orientations"] = turn(quats, by)
        return generalised.replace(joint_names=trajectory.joint_names, **channels)

    @staticmethod
    def _task_turns(quats: np.ndarray, times: np.ndarray, task: Task) -> Rotation | None:
        """The rotations, one per sample, that take ``quats`` to the task's start and goal
        orientations (module docstring); ``None`` when the task gives none."""
        if task.start_orientation is None or task.goal_orientation is None:
            return None
        from scipy.spatial.transform import Rotation, Slerp

        at_start = rotations(task.start_orientation) * rotations(quats[0]).inv()
        at_goal = rotations(task.goal_orientation) * rotations(quats[-1]).inv()
        phase = (times - times[0]) / (times[-1] - times[0])
        ends = Rotation.concatenate([at_start, at_goal])
        return Slerp([0.0, 1.0], ends)(np.clip(phase, 0.0, 1.0))

    def turns(self, n_points: int) -> Rotation | None:
        """The rotation of the positions' map at each of the last :meth:`adapt`'s
        ``n_points`` samples, which turns the orientations when the task gives none
        (``None``: the identity, the default)."""
        return None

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
        return Task(start, goal, via, task.derived, task.start_orientation, task.goal_orientation)

    @abstractmethod
    def adapt(
        self, trajectory: Demonstration, task: Task, demos: DemoSet | None = None
    ) -> Demonstration:
        """The generalised trajectory; ``task`` is checked against ``trajectory``
        (:meth:`check_task`)."""

    def report(self) -> dict[str, Any]:
        return {}
