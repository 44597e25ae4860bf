"""Online re-planning: the next commanded point, one control tick at a time, for a goal that
moves while a path is drawn (issue 15).

A :class:`Replanner` is stepped once per tick with the current goal:

* :class:`SimilarityReplanner` (``robot.replan=affine``): the part of the path not yet executed
  is re-mapped by the similarity that keeps the current commanded point and sends the path's
  end to the current goal (:func:`lfdkit.generalisers.affine.similarity_about`, the affine
  generaliser's ``off_chord=scaled`` map), so the command never jumps and the rest of the path
  keeps its shape. Where the remaining path's chord (or the new one) is too short to fix a
  similarity, the rest of the path is pulled to the goal by a displacement growing linearly
  with arc length instead (:func:`pull_to`). The timing is then re-done for the re-mapped rest
  within the speed and acceleration limits (:mod:`lfdkit.timing`), in O(n) numpy per tick and
  no new objects.
* :class:`DmpReplanner` (``robot.replan=dmp``): the peer, the DMP of :mod:`lfdkit.primitives`
  imitating the statically timed path and stepped once per tick with its goal set to the
  current goal.

The goal comes from a :data:`GoalSource`: scripted motions from the robot's config
(:class:`GoalMotion`: a steady drift, a jump at a given time, a circle) or any Python callable,
e.g. one fed by a ROS node (:meth:`lfdkit.robots.base.Robot.set_goal_source`). The robots tick
a re-planner through :class:`lfdkit.robots.online.OnlineRun`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from lfdkit.errors import ConfigError, DataError
from lfdkit.generalisers._points import via_point_indices
from lfdkit.generalisers.affine import similarity_about
from lfdkit.primitives import DmpStepper, dmp_weights
from lfdkit.timing import arc_length, sample_progress, speed_profile
from lfdkit.types import MAX_MAGNITUDE

#: ``time_s -> goal`` ``(3,)`` world metres at that time since the drawing started, or
#: ``(k + 1, 3)``: the via-points to pass, in order, then the goal; ``None`` keeps the last.
GoalSource = Callable[[float], "np.ndarray | None"]
Motion = Literal["none", "drift", "jump", "circle"]
#: Preview ticks a re-planner gives beyond the next command (the UR5e's feedforward needs them).
PREVIEW_TICKS = 3
#: Remaining chords shorter than this fraction of the remaining path's extent are not re-mapped
#: by a similarity (its scale would blow up) but pulled to the goal (:func:`pull_to`).
MIN_CHORD_FRACTION = 0.2


@dataclass(frozen=True)
class GoalMotion:
    """A scripted goal motion, in dataset units, starting from the trajectory's own end.

    Attributes:
        motion: ``none``, ``drift`` (``velocity`` units/s from t = 0), ``jump`` (by ``offset``
            at ``jump_s`` s) or ``circle`` (radius ``radius`` units, one turn per ``period_s``
            s, through the end at t = 0, counter-clockwise in the plane).
        velocity, offset: ``(2,)`` or ``(3,)`` dataset units (per second) in the plane frame.
    """

    motion: Motion = "none"
    velocity: tuple[float, ...] = (0.0, 0.0)
    jump_s: float = 1.0
    offset: tuple[float, ...] = (0.0, 0.0)
    radius: float = 0.0
    period_s: float = 2.0

    def __post_init__(self) -> None:
        if self.motion not in ("none", "drift", "jump", "circle"):
            raise ConfigError(
                f"robot.goal_motion = {self.motion!r} should be none, drift, jump or circle"
            )
        for key, value in (("goal_velocity", self.velocity), ("goal_offset", self.offset)):
            if len(value) not in (2, 3) or not np.all(np.isfinite(value)):
                raise ConfigError(
                    f"robot.{key} = {list(value)} needs 2 or 3 finite coordinates in dataset "
                    "units (per second for the velocity)"
                )
        if self.jump_s < 0 or self.radius < 0 or not self.period_s > 0:
            raise ConfigError(
                f"robot.goal_jump_s and robot.goal_radius must be >= 0 and robot.goal_period_s "
                f"> 0; got {self.jump_s}, {self.radius}, {self.period_s}"
            )
        for key, value in (
            ("goal_velocity", self.velocity),
            ("goal_offset", self.offset),
            ("goal_radius", (self.radius,)),
        ):
            largest = max(abs(float(v)) for v in value)
            if largest > MAX_MAGNITUDE:
                raise ConfigError(
                    f"robot.{key} = {list(value) if len(value) > 1 else value[0]} moves the goal "
                    f"by more than {MAX_MAGNITUDE:g} dataset units (per second for a drift), "
                    "beyond lfdkit's "
                    "data range, where the re-planner's squared distances overflow; give a "
                    "motion the pen could follow"
                )

    def displacement(self, time_s: float) -> np.ndarray:
        """``(3,)`` dataset units the goal has moved by at ``time_s``."""
        if self.motion == "drift":
            moved = np.asarray(self.velocity, float) * time_s
        elif self.motion == "jump":
            moved = np.asarray(self.offset, float) * float(time_s >= self.jump_s)
        elif self.motion == "circle":
            angle = 2.0 * np.pi * time_s / self.period_s
            moved = self.radius * np.array([np.sin(angle), 1.0 - np.cos(angle)])
        else:
            moved = np.zeros(3)
        return np.pad(moved, (0, 3 - len(moved)))

    def source(self, end: np.ndarray, plane_axes: np.ndarray) -> GoalSource:
        """The world goal source for a path ending at ``end`` ``(3,)`` m; ``plane_axes``
        ``(3, 3)`` maps dataset units to world metres (``scale * rotation``)."""
        end = np.asarray(end, float)

        def goal(time_s: float) -> np.ndarray:
            return end + plane_axes @ self.displacement(time_s)

        return goal


def _lengths(vectors: np.ndarray) -> np.ndarray:
    """``(m,)`` Euclidean lengths of ``vectors`` ``(m, 3)``."""
    return np.sqrt(np.einsum("ij,ij->i", vectors, vectors))


def pull_to(points: np.ndarray, goal: np.ndarray) -> None:
    """Move ``points`` ``(m, 3)`` m in place so the last reaches ``goal``, each by the end's
    displacement times its share of the arc length from the first (which stays)."""
    steps = _lengths(np.diff(points, axis=0))
    total = steps.sum()
    share = np.concatenate([[0.0], np.cumsum(steps) / total]) if total > 0 else np.ones(len(points))
    share[0] = 0.0
    points += share[:, None] * (goal - points[-1])


class Replanner(Protocol):
    """One control tick at a time: the next commanded point for the current goal."""

    done: bool

    def step(self, goal: np.ndarray) -> np.ndarray:
        """Advance one tick towards ``goal`` ``(3,)`` m (or ``(k + 1, 3)``: via-points, then
        the goal); return the command ``(3,)`` m."""

    def preview(self) -> np.ndarray:
        """``(PREVIEW_TICKS, 3)`` m: the commands of the next ticks if the goal stays put."""

    def plan(self) -> np.ndarray:
        """``(m, 3)`` m: the rest of the path as now planned, from the last command."""

    def remaining_s(self) -> float:
        """Seconds the rest of the path takes on its static timing (the goal's prediction
        horizon)."""


class SimilarityReplanner:
    """The rest of ``path`` re-mapped by a similarity and re-timed at every tick.

    Args:
        path: ``(n, 3)`` m, the path to draw (the robot's mapped trajectory).
        rate_hz: control ticks per second.
        max_speed: m/s; no command step is longer than ``max_speed / rate_hz``.
        max_acceleration: m/s^2, tangential and centripetal, as in
            :func:`lfdkit.timing.speed_profile`.

    The speed allowed at each point of the remaining path comes from the path's own
    rest-to-rest profile without the speed cap (computed once): a similarity of scale ``k``
    multiplies it by ``sqrt(k)`` (curvature and braking distance both scale), then the cap
    ``max_speed`` applies. The speed changes by at most ``max_acceleration / rate_hz`` a tick.
    """

    def __init__(
        self, path: np.ndarray, rate_hz: float, max_speed: float, max_acceleration: float
    ) -> None:
        self.path = np.array(path, dtype=float)
        self.dt = 1.0 / rate_hz
        self.max_speed, self.max_acceleration = max_speed, max_acceleration
        self.base_arc = arc_length(self.path)
        self.profile_along, speed, _ = speed_profile(self.path, np.inf, max_acceleration)
        # Squared speeds interpolate exactly on the constant-acceleration ramps of the profile.
        self.profile_speed2 = speed**2
        seconds, distance = sample_progress(
            self.profile_along, np.minimum(speed, max_speed), 1000.0
        )
        self._static_time = (distance, seconds)  # static timing: seconds to reach a distance
        self.points = self.path.copy()  # the plan: rows from self.index on are not executed
        self._arc = self.base_arc.copy()  # cumulative arc length of self.points, m
        self._base = self.base_arc.copy()  # where each row of self.points was on ``path``, m
        self.index, self.fraction, self.speed = 0, 0.0, 0.0
        self.goal_speed = 0.0  # m/s, from the last two goals
        self.via_indices: np.ndarray | None = None  # rows of path nearest the via-points
        self.done = False

    # -- geometry of the plan ----------------------------------------------------------------

    def _locate(self, index: int, fraction: float, distance: float) -> tuple[int, float]:
        """The plan position ``distance`` m along the plan from ``(index, fraction)``, at most
        the end."""
        arc = self._arc
        target = arc[index] + fraction * (arc[index + 1] - arc[index]) + distance
        if target >= arc[-1]:
            return len(arc) - 2, 1.0
        new_index = index + int(np.searchsorted(arc[index:], target, side="right")) - 1
        segment = arc[new_index + 1] - arc[new_index]
        return new_index, (target - arc[new_index]) / segment if segment > 0 else 0.0

    def _point(self, index: int, fraction: float) -> np.ndarray:
        return self.points[index] + fraction * (self.points[index + 1] - self.points[index])

    def _on_path(self, index: int, fraction: float) -> float:
        """Arc length (m) along the original ``path`` of a plan position."""
        return self._base[index] + fraction * (self._base[index + 1] - self._base[index])

    def _allowed_speed(self, index: int, fraction: float, scale: float) -> float:
        on_path = self._on_path(index, fraction)
        cap2 = float(np.interp(on_path, self.profile_along, self.profile_speed2))
        return min(self.max_speed, np.sqrt(scale * cap2))

    def _scale(self) -> float:
        """Length of the plan's rest over the original path's rest (1 for a static goal)."""
        plan_rest = self._arc[-1] - self._arc[self.index]
        path_rest = self._base[-1] - self._base[self.index]
        return plan_rest / path_rest if path_rest > 0 else 1.0

    def _advance(
        self, index: int, fraction: float, speed: float, scale: float
    ) -> tuple[int, float, float, bool]:
        """One tick of the timing from ``(index, fraction)`` at ``speed`` m/s: returns
        ``(index, fraction, speed, finished)``. The speed allowed where the tick would end at
        full acceleration bounds the new speed, but never below twice the goal's speed (else
        the pen could not catch a goal that keeps moving); the path is finished once the rest
        is shorter than a tick's travel from rest plus the goal's travel in two ticks."""
        dt, accel = self.dt, self.max_acceleration
        ahead = self._locate(index, fraction, (speed + 0.5 * accel * dt) * dt)
        allowed = max(self._allowed_speed(*ahead, scale), 2.0 * self.goal_speed)
        new_speed = min(speed + accel * dt, allowed, self.max_speed)
        travel = 0.5 * (speed + new_speed) * dt
        arc = self._arc
        rest = arc[-1] - arc[index] - fraction * (arc[index + 1] - arc[index])
        slack = (0.5 * accel * dt + 2.0 * self.goal_speed) * dt
        if rest <= min(travel + slack, self.max_speed * dt):
            return len(arc) - 2, 1.0, new_speed, True
        return *self._locate(index, fraction, travel), new_speed, False

    # -- the tick ----------------------------------------------------------------------------

    def remap(self, anchors: np.ndarray) -> None:
        """Re-map the plan's rest from the current command through ``anchors`` ``(k + 1, 3)``
        m (the via-points ahead, then the goal), piece by piece (O(n)).

        The via-points split the path where it passed nearest them on the first call
        (:func:`~lfdkit.generalisers._points.via_point_indices`); those already passed are
        dropped. Each piece is re-mapped by the similarity sending its ends to its anchors
        (:meth:`_remap_piece`), the first one about the current command.
        """
        index, fraction = self.index, self.fraction
        here = self._point(index, fraction)
        # The command becomes the first row of the rest (the row behind it is executed).
        self.points[index] = here
        self._arc[index] += fraction * (self._arc[index + 1] - self._arc[index])
        self._base[index] += fraction * (self._base[index + 1] - self._base[index])
        self.fraction = 0.0
        if self.via_indices is None:
            vias = list(anchors[:-1])
            self.via_indices = via_point_indices(self.path, vias) if vias else np.zeros(0, int)
        if len(anchors) - 1 != len(self.via_indices):
            raise DataError(
                f"the goal source gave {len(anchors) - 1} via-points, after "
                f"{len(self.via_indices)} at the start; keep their number"
            )
        ahead = self.via_indices > index
        if not ahead.any():  # one piece: the common case, kept lean
            if np.array_equal(self.points[-1], anchors[-1]):
                return
            self._remap_piece(self.points[index + 1 :], here, here, anchors[-1])
        else:
            bounds = [index, *self.via_indices[ahead].tolist(), len(self.points) - 1]
            targets = np.vstack([here, anchors[:-1][ahead], anchors[-1]])
            if np.array_equal(self.points[bounds[1:]], targets[1:]):
                return
            starts = self.points[bounds[:-1]].copy()  # before any piece moves them
            for j in range(len(bounds) - 1):
                rows = self.points[bounds[j] + 1 : bounds[j + 1] + 1]
                self._remap_piece(rows, starts[j], targets[j], targets[j + 1])
        rest = self.points[index:]
        self._arc[index + 1 :] = self._arc[index] + np.cumsum(_lengths(rest[1:] - rest[:-1]))

    @staticmethod
    def _remap_piece(
        rows: np.ndarray, start: np.ndarray, new_start: np.ndarray, new_end: np.ndarray
    ) -> None:
        """Move ``rows`` ``(m, 3)`` m (a piece after its first point ``start``) in place so
        that ``start`` goes to ``new_start`` and the last row to ``new_end``: by a similarity,
        or, where the piece's chord (or the new one) is under :data:`MIN_CHORD_FRACTION` of
        its extent, by a translation and :func:`pull_to`."""
        offsets = rows - start
        lengths = _lengths(offsets)
        if min(lengths[-1], math.dist(new_end, new_start)) > MIN_CHORD_FRACTION * lengths.max():
            linear = similarity_about(start, rows[-1], start + (new_end - new_start))
            rows[:] = new_start + offsets @ linear.T
            rows[-1] = new_end
        else:
            piece = np.vstack([new_start, new_start + offsets])
            pull_to(piece, new_end)
            rows[:] = piece[1:]

    def step(self, goal: np.ndarray) -> np.ndarray:
        anchors = np.reshape(goal, (-1, 3))
        self.goal_speed = float(np.linalg.norm(anchors[-1] - self.points[-1])) / self.dt
        self.remap(anchors)
        index, fraction, speed, finished = self._advance(
            self.index, self.fraction, self.speed, self._scale()
        )
        self.index, self.fraction, self.speed, self.done = index, fraction, speed, finished
        if finished:
            self.speed = 0.0
            return self.points[-1].copy()
        return self._point(index, fraction)

    def preview(self) -> np.ndarray:
        state = (self.index, self.fraction, self.speed, self.done)
        scale = self._scale()
        ahead = []
        for _ in range(PREVIEW_TICKS):
            if state[3]:
                ahead.append(self.points[-1])
                continue
            state = self._advance(state[0], state[1], state[2], scale)
            ahead.append(self.points[-1] if state[3] else self._point(state[0], state[1]))
        return np.array(ahead)

    def plan(self) -> np.ndarray:
        return np.vstack([self._point(self.index, self.fraction), self.points[self.index + 1 :]])

    def remaining_s(self) -> float:
        """The original path's static time from here to its end, times the plan's scale ``k``
        (a rest ``k`` times as long takes about ``k`` times as long at the speed limit), at
        most 2: the scale follows the predicted goal, which follows the scale."""
        distance, seconds = self._static_time
        on_path = self._on_path(self.index, self.fraction)
        static = float(seconds[-1] - np.interp(on_path, distance, seconds))
        return static * min(self._scale(), 2.0)


class DmpReplanner:
    """The peer: a DMP imitating the statically timed path, stepped with the current goal.

    Args:
        times: ``(m,)`` s and ``waypoints`` ``(m, 3)`` m: the static plan at the control rate.
        rate_hz: control ticks per second (the DMP's ``dt``).
        n_weights_per_dim, alpha_y, beta_y: as for the ``dmp`` generaliser.
    """

    def __init__(
        self,
        times: np.ndarray,
        waypoints: np.ndarray,
        rate_hz: float,
        n_weights_per_dim: int = 30,
        alpha_y: float = 25.0,
        beta_y: float = 6.25,
    ) -> None:
        weights = dmp_weights(times, waypoints, n_weights_per_dim, alpha_y, beta_y, 0.0)
        duration = float(times[-1] - times[0])
        self.dmp = DmpStepper(
            weights, waypoints[0], waypoints[-1], duration, 1.0 / rate_hz, alpha_y, beta_y
        )
        self.n_ticks = len(times) - 1
        self.ticks = 0
        self.done = False

    def step(self, goal: np.ndarray) -> np.ndarray:
        if np.ndim(goal) > 1 and len(goal) > 1:
            raise ConfigError(
                "robot.replan=dmp cannot pass through via-points (a DMP only takes a goal); "
                "use robot.replan=affine"
            )
        command = self.dmp.step(np.reshape(goal, (-1, 3))[-1])
        self.ticks += 1
        self.done = self.ticks >= self.n_ticks
        return command

    def preview(self) -> np.ndarray:
        return self.dmp.rollout(PREVIEW_TICKS)[1:]

    def plan(self) -> np.ndarray:
        """The DMP's rollout from its state to the current goal, ``(k, 3)`` m."""
        return self.dmp.rollout(max(self.n_ticks - self.ticks, 1))

    def remaining_s(self) -> float:
        return max(self.n_ticks - self.ticks, 0) * self.dmp.dt
