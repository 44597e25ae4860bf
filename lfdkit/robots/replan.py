"""Online re-planning: the goal moves while a drawing robot executes (issue 15).

At every control tick a re-planner turns the current goal into the next commanded point:

* ``affine``: the part of the path not yet executed is re-mapped by the similarity that keeps
  the current commanded point and sends the path's end to the current goal
  (:func:`similarity_about`, the affine generaliser's ``off_chord=scaled`` mode), so the command
  never jumps and the rest of the path keeps its shape. Where the remaining path's chord (or the
  new one) is too short to fix a similarity, the rest of the path is pulled to the goal by a
  displacement growing linearly with arc length instead (:func:`pull_to`). The timing is then
  re-done for the re-mapped rest within the speed and acceleration limits
  (:class:`SimilarityReplanner`), in O(n) numpy per tick and no new objects.
* ``dmp``: the peer, ``movement_primitives``' DMP imitating the statically timed path and
  stepped once per tick with its goal set to the current goal (``configure(goal_y=...)``).

The goal comes from a :data:`GoalSource`: scripted motions from the robot's config
(:class:`GoalMotion`: a steady drift, a jump at a given time, a circle) or any Python callable,
e.g. one fed by a ROS node (:meth:`lfdkit.robots.base.Robot.set_goal_source`). The robots use
all this through :class:`lfdkit.robots.online.ReplanningRobot`.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from lfdkit.errors import ConfigError, DataError
from lfdkit.generalisers._points import via_point_indices
from lfdkit.robots._drawing import arc_length, sample_progress, speed_profile
from lfdkit.types import MAX_MAGNITUDE

#: ``time_s -> goal`` ``(3,)`` world metres at that time since the drawing started, or
#: ``(k + 1, 3)``: the via-points to pass, in order, then the goal; ``None`` keeps the last.
GoalSource = Callable[[float], "np.ndarray | None"]
Motion = Literal["none", "drift", "jump", "circle"]
#: Preview ticks a re-planner gives beyond the next command (the UR5e's feedforward needs them).
PREVIEW_TICKS = 3
#: Ticks over which the goal's velocity is estimated for its prediction (the median, so a jump
#: in one tick is ignored).
PREDICTION_TICKS = 5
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


def similarity_about(pivot: np.ndarray, end: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The ``(3, 3)`` linear part ``k R`` of the similarity fixing ``pivot`` that sends ``end``
    to ``goal`` (all ``(3,)`` m): ``R`` the least rotation turning ``end - pivot`` towards
    ``goal - pivot`` (about their cross product), ``k`` the ratio of their lengths.

    For a goal in the path's plane this is the affine generaliser's ``off_chord=scaled`` map
    fitted with start ``pivot`` (a test checks the two agree).
    """
    # Plain floats: numpy's overhead on 3-vectors would cost more than the whole O(n) re-map.
    cx, cy, cz = (end - pivot).tolist()
    nx, ny, nz = (goal - pivot).tolist()
    length, new_length = (
        math.sqrt(cx * cx + cy * cy + cz * cz),
        math.sqrt(nx * nx + ny * ny + nz * nz),
    )
    ux, uy, uz = cx / length, cy / length, cz / length
    vx, vy, vz = nx / new_length, ny / new_length, nz / new_length
    ax, ay, az = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    cosine = ux * vx + uy * vy + uz * vz
    if cosine > -1.0 + 1e-12:
        cross = np.array([[0.0, -az, ay], [az, 0.0, -ax], [-ay, ax, 0.0]])
        rotation = np.eye(3) + cross + cross @ cross / (1.0 + cosine)
    else:  # turned half way round: about any axis normal to the chord
        axis = np.cross([ux, uy, uz], [1.0, 0.0, 0.0] if abs(ux) < 0.9 else [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        rotation = 2.0 * np.outer(axis, axis) - np.eye(3)
    return (new_length / length) * rotation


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
            :func:`lfdkit.robots._drawing.speed_profile`.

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
        from lfdkit.primitives import dmp_weights, import_library

        weights = dmp_weights(times, waypoints, n_weights_per_dim, alpha_y, beta_y, 0.0)
        self.dmp = import_library("dmp").DMP(
            3,
            execution_time=float(times[-1] - times[0]),
            dt=1.0 / rate_hz,
            n_weights_per_dim=n_weights_per_dim,
            alpha_y=alpha_y,
            beta_y=beta_y,
        )
        self.dmp.forcing_term.weights_[:, :] = weights
        self.dmp.configure(start_y=waypoints[0].copy(), goal_y=waypoints[-1].copy())
        self.n_ticks = len(times) - 1
        self.ticks = 0
        self.y, self.yd = waypoints[0].copy(), np.zeros(3)
        self.done = False

    def step(self, goal: np.ndarray) -> np.ndarray:
        if np.ndim(goal) > 1 and len(goal) > 1:
            raise ConfigError(
                "robot.replan=dmp cannot pass through via-points (a DMP only takes a goal); "
                "use robot.replan=affine"
            )
        self.dmp.configure(goal_y=np.reshape(goal, (-1, 3))[-1].astype(float))
        self.y, self.yd = self.dmp.step(self.y, self.yd)
        self.ticks += 1
        self.done = self.ticks >= self.n_ticks
        return self.y.copy()

    def preview(self) -> np.ndarray:
        return self._rollout(PREVIEW_TICKS)[1:]

    def _rollout(self, n_ticks: int) -> np.ndarray:
        """``(n_ticks + 1, 3)`` m: the state and the next ``n_ticks`` steps, the DMP restored."""
        dmp = self.dmp
        saved = (dmp.t, dmp.last_t, dmp.initialized, dmp.current_y.copy(), dmp.current_yd.copy())
        y, yd, ahead = self.y, self.yd, [self.y]
        for _ in range(n_ticks):
            y, yd = dmp.step(y, yd)
            ahead.append(y)
        dmp.t, dmp.last_t, dmp.initialized, dmp.current_y, dmp.current_yd = saved
        return np.array(ahead)

    def plan(self) -> np.ndarray:
        """The DMP's rollout from its state to the current goal, ``(k, 3)`` m."""
        return self._rollout(max(self.n_ticks - self.ticks, 1))

    def remaining_s(self) -> float:
        return max(self.n_ticks - self.ticks, 0) * self.dmp.dt_


@dataclass
class OnlineRecord:
    """What happened tick by tick in an online run (tick 0 is the start, before any re-plan).

    Attributes:
        times: ``(m,)`` s. ``commanded``, ``goals``: ``(m, 3)`` m, world frame (the goal
            without the via-points).
        replan_s: ``(m - 1,)`` wall-clock seconds each tick's re-plan took.
        replan_cpu_s: ``(m - 1,)`` the same in this process's CPU time, which leaves out the
            time the OS gave other processes (what the re-plan itself costs on a busy machine).
        plans: ``(tick, (k, 3) m)`` snapshots of the planned rest of the path.
        method: the re-planner (``affine`` or ``dmp``).
    """

    times: np.ndarray
    commanded: np.ndarray
    goals: np.ndarray
    replan_s: np.ndarray
    replan_cpu_s: np.ndarray
    plans: list[tuple[int, np.ndarray]] = field(default_factory=list)
    method: str = ""


@dataclass(frozen=True)
class Tick:
    """One control tick: its number, the command ``(3,)`` m, the commands planned for the next
    :data:`PREVIEW_TICKS` ticks ``(PREVIEW_TICKS, 3)`` m and the goal ``(3,)`` m."""

    index: int
    command: np.ndarray
    preview: np.ndarray
    goal: np.ndarray


def goal_rows(wanted: object) -> np.ndarray | None:
    """What a goal source returned as float ``(3,)`` or ``(k + 1, 3)`` world metres, or
    ``None`` when it is no such thing: not an array or a list of real numbers (a string, a
    mapping, a generator, a ragged list), empty, not finite or beyond lfdkit's data range."""
    try:
        rows = np.asarray(wanted)
    except (TypeError, ValueError, OverflowError):  # ragged lists, objects numpy refuses
        return None
    if rows.dtype.kind not in "iuf" or rows.ndim not in (1, 2) or rows.size == 0:
        return None
    rows = rows.astype(float)
    if rows.shape[-1] != 3 or not np.all(np.isfinite(rows)):
        return None
    return rows if float(np.max(np.abs(rows))) <= MAX_MAGNITUDE else None


class OnlineRun:
    """Ticks a re-planner with a goal source until it is done; iterate :meth:`ticks`.

    Args:
        replanner: a :class:`Replanner` starting at ``start`` ``(3,)`` m.
        source: the goal source; ``first_goal`` ``(3,)`` m is the goal before it is asked.
        rate_hz: control ticks per second.
        max_ticks: ticks after which a goal that is never reached raises :class:`DataError`.
        expected_ticks: the static plan's length; plans are kept at ``n_snapshots`` ticks
            spread over it.
        predict: give the re-planner the goal extrapolated to the end of the path
            (:meth:`predicted`) instead of the goal itself.
    """

    def __init__(
        self,
        replanner: Replanner,
        source: GoalSource,
        start: np.ndarray,
        first_goal: np.ndarray,
        rate_hz: float,
        max_ticks: int,
        expected_ticks: int,
        predict: bool = False,
        n_snapshots: int = 6,
    ) -> None:
        self.replanner, self.source = replanner, source
        self.start, self.first_goal = np.asarray(start, float), np.asarray(first_goal, float)
        self.rate_hz, self.max_ticks = rate_hz, max_ticks
        self.every = max(1, expected_ticks // (n_snapshots + 1))
        self.n_snapshots = n_snapshots
        self.predict = predict
        self.record: OnlineRecord | None = None

    def _goal(self, time_s: float, goal: np.ndarray) -> np.ndarray:
        """The source's goal at ``time_s``, checked: ``(3,)`` or ``(k + 1, 3)`` m."""
        wanted = self.source(time_s)
        if wanted is None:
            return goal
        checked = goal_rows(wanted)
        if checked is None:
            shown = repr(wanted)
            shown = shown if len(shown) <= 80 else f"{shown[:77]}..."
            raise DataError(
                f"the goal source gave {shown} ({type(wanted).__name__}) at {time_s:.3f} s; it "
                "must return the goal as 3 finite world coordinates in metres, or rows "
                "[via-point, ..., goal] of 3 (or None to keep the goal)"
            )
        return checked

    def predicted(self, goals: list[np.ndarray]) -> np.ndarray:
        """The last of ``goals`` with its goal (last row) moved on at the goal's velocity
        (median over the last :data:`PREDICTION_TICKS` ticks, so one jump does not count) for
        the time the re-planner will have left after this tick: a goal moving steadily is met
        where it will be. Via-points are not predicted."""
        anchors = np.reshape(goals[-1], (-1, 3)).copy()
        recent = np.array([np.reshape(g, (-1, 3))[-1] for g in goals[-PREDICTION_TICKS - 1 :]])
        if len(recent) < 2:
            return goals[-1]
        velocity = np.median(np.diff(recent, axis=0), axis=0) * self.rate_hz
        horizon = max(self.replanner.remaining_s() - 1.0 / self.rate_hz, 0.0)
        anchors[-1] += velocity * horizon
        return anchors if np.ndim(goals[-1]) > 1 else anchors[0]

    def ticks(self) -> Iterator[Tick]:
        """Yields a :class:`Tick` per control tick, the start first, so a robot can send each
        command as it comes; :attr:`record` is set at the end."""
        replanner, dt = self.replanner, 1.0 / self.rate_hz
        goal = self.first_goal  # the source's last answer: (3,), or (k + 1, 3) with via-points
        recent = deque([goal], maxlen=PREDICTION_TICKS + 1)
        commanded, goals, replan_s, replan_cpu_s = [self.start], [goal], [], []
        plans: list[tuple[int, np.ndarray]] = []
        yield Tick(0, self.start, replanner.preview(), goal)
        tick = 0
        while not replanner.done:
            tick += 1
            if tick > self.max_ticks:
                raise DataError(
                    f"online re-planning did not reach the goal in {self.max_ticks} ticks "
                    f"({self.max_ticks * dt:.1f} s); the goal moved away faster than the pen "
                    "can follow (robot.max_speed)"
                )
            goal = self._goal(tick * dt, goal)
            recent.append(goal)
            started, started_cpu = time.perf_counter(), time.process_time()
            command = replanner.step(self.predicted(list(recent)) if self.predict else goal)
            replan_s.append(time.perf_counter() - started)
            replan_cpu_s.append(time.process_time() - started_cpu)
            if tick % self.every == 0 and len(plans) < self.n_snapshots:
                plans.append((tick, replanner.plan()))
            commanded.append(command)
            goals.append(np.reshape(goal, (-1, 3))[-1])
            yield Tick(tick, command, replanner.preview(), goals[-1])
        self.record = OnlineRecord(
            np.arange(len(commanded)) * dt,
            np.array(commanded),
            np.array(goals),
            np.array(replan_s),
            np.array(replan_cpu_s),
            plans,
        )
