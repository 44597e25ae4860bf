"""The drawing robots' online mode (``robot.replan``): execute while the goal moves.

:class:`ReplanningRobot` is the ``kinematic`` and ``ur5e`` robots' base: with ``replan`` set it
ticks a re-planner of :mod:`lfdkit.generalisers.replan` at the control rate
(:class:`OnlineRun`, which asks the goal source and records every tick), checks every command
against the arm's reach before it is sent, and scores the run (``robot.online.*`` in
``metrics.json``, ``figures/replan.png``).
"""

from __future__ import annotations

import time
from abc import abstractmethod
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from lfdkit.errors import ConfigError, DataError
from lfdkit.generalisers.replan import (
    DmpReplanner,
    GoalMotion,
    GoalSource,
    Replanner,
    SimilarityReplanner,
)
from lfdkit.plugin import Forward
from lfdkit.robots._drawing import DrawingConfig, DrawingRobot, compare_paths
from lfdkit.robots.base import Execution
from lfdkit.schema import param

if TYPE_CHECKING:
    from lfdkit.plotting import ViewFrame

from lfdkit.types import MAX_MAGNITUDE, Demonstration

Method = Literal["none", "affine", "dmp"]
#: Ticks over which the goal's velocity is estimated for its prediction (the median, so a jump
#: in one tick is ignored).
PREDICTION_TICKS = 5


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


def continuity(commanded: np.ndarray, rate_hz: float) -> dict[str, float]:
    """Largest command step (mm), acceleration (m/s^2) and jerk (m/s^3) of ``commanded``
    ``(m, 3)`` m sampled at ``rate_hz`` (finite differences)."""
    velocity = np.diff(commanded, axis=0) * rate_hz
    acceleration = np.diff(velocity, axis=0) * rate_hz
    jerk = np.diff(acceleration, axis=0) * rate_hz

    def largest(values: np.ndarray) -> float:
        return float(np.linalg.norm(values, axis=1).max()) if len(values) else 0.0

    return {
        "max_step_mm": 1000.0 * largest(velocity) / rate_hz,
        "max_acceleration": largest(acceleration),
        "max_jerk": largest(jerk),
    }


def summarise(record: OnlineRecord, rate_hz: float, max_speed: float) -> dict[str, float]:
    """The ``robot.replan.*`` metrics of an online run (without the tracking ones)."""
    replan_ms = 1000.0 * record.replan_s
    return {
        "replan_ms_median": float(np.median(replan_ms)),
        "replan_ms_p99": float(np.percentile(replan_ms, 99)),
        "replan_cpu_ms_p99": 1000.0 * float(np.percentile(record.replan_cpu_s, 99)),
        "n_ticks": len(record.replan_s),
        "step_limit_mm": 1000.0 * max_speed / rate_hz,
        **continuity(record.commanded, rate_hz),
        "goal_moved_mm": 1000.0 * float(np.linalg.norm(record.goals[-1] - record.goals[0])),
    }


@dataclass(frozen=True)
class OnlineConfig(DrawingConfig):
    """A drawing robot's parameters with those of the online mode (``replan``, ``goal_*``)."""

    replan: str = param(
        "none",
        "none: execute the plan as it is; affine: re-map the rest of the path by a similarity "
        "every tick; dmp: the peer",
    )
    goal_motion: str = param("none", "scripted goal motion: none, drift, jump or circle")
    goal_velocity: list[float] = param((0.0, 0.0), "drift velocity, dataset units/s (plane frame)")
    goal_jump_s: float = param(1.0, "time of the jump, s", ge=0)
    goal_offset: list[float] = param((0.0, 0.0), "the jump, dataset units (plane frame)")
    goal_radius: float = param(0.0, "radius of the circle, dataset units", ge=0)
    goal_period_s: float = param(2.0, "one turn of the circle takes this long, s", gt=0)
    predict_goal: bool = param(False, "aim at the goal extrapolated from its recent motion")

    @property
    def motion(self) -> GoalMotion:
        """The scripted goal motion the ``goal_*`` keys describe (checked there)."""
        return GoalMotion(
            self.goal_motion,  # type: ignore[arg-type]
            tuple(self.goal_velocity),
            self.goal_jump_s,
            tuple(self.goal_offset),
            self.goal_radius,
            self.goal_period_s,
        )

    def check(self) -> None:
        super().check()
        replan = check_method(self._owner(), self.replan)
        motion = self.motion
        if replan != "none" and self.timing != "max_speed":
            self.fail(
                f"robot.replan={replan} re-times the path at every tick as fast as the limits "
                "allow; set robot.timing=max_speed"
            )
        if replan == "none" and motion.motion != "none":
            self.fail(
                f"goal_motion={motion.motion} needs robot.replan=affine (or dmp, the peer) to "
                "follow the moving goal"
            )


class ReplanningRobot(DrawingRobot):
    """A drawing robot with an online mode: ``replan`` ``affine`` or ``dmp`` re-plans every
    control tick for a goal that moves (scripted by the ``goal_*`` keys, or any Python
    :data:`GoalSource` given to :meth:`set_goal_source`). Parameters: :class:`OnlineConfig`.

    Subclasses implement :meth:`_track_online`.
    """

    config: OnlineConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self._goal_source: GoalSource | None = None

    replan: Forward[Method] = Forward()
    predict_goal: Forward[bool] = Forward()
    #: The scripted goal motion of the ``goal_*`` parameters.
    motion: Forward[GoalMotion] = Forward()

    def set_goal_source(self, source: GoalSource | None) -> None:
        """Follow ``source`` (``time_s -> (3,)`` world metres, or None to keep the goal) in
        the next executions instead of the scripted ``goal_*`` motion; None goes back to it.
        ``robot.plane.to_world([[x, y]])[0]`` turns dataset units into world metres."""
        if source is not None and not callable(source):
            raise ConfigError(
                f"robot '{self.registry_name}': a goal source must be callable "
                f"(time_s -> world goal), got {type(source).__name__}"
            )
        self._goal_source = source

    def execute(self, trajectory: Demonstration) -> Execution:
        """Draw ``trajectory``; online (re-planned every tick) unless ``replan`` is none."""
        if self.replan == "none":
            if self._goal_source is not None:
                raise ConfigError(
                    f"robot '{self.registry_name}': a goal source is set but robot.replan is "
                    "none; set robot.replan=affine (or dmp) to follow it"
                )
            return super().execute(trajectory)
        return self._execute_online(trajectory)

    def _execute_online(self, trajectory: Demonstration) -> Execution:
        times, waypoints = self.plan(trajectory)  # reach check and the static timing
        world = self.plane.to_world(trajectory.positions)
        rate = self.control_freq
        replanner: Replanner
        if self.replan == "dmp":
            replanner = DmpReplanner(times, waypoints, rate)
        else:
            replanner = SimilarityReplanner(world, rate, self.max_speed, self.max_acceleration)
        source = self._goal_source or self.motion.source(
            world[-1], self.plane.scale * self.plane.rotation
        )
        run = OnlineRun(
            replanner,
            source,
            waypoints[0],
            world[-1],
            rate,
            20 * len(times),
            len(times),
            self.predict_goal,
        )
        executed, frames, info, final = self._track_online(self._reachable(run.ticks()), waypoints)
        record = run.record
        assert record is not None  # the ticks ran to the end
        record.method = self.replan
        execution = Execution(record.commanded, executed, record.times, frames, {}, record)
        from lfdkit.metrics.trajectory import procrustes

        online = {
            "method": self.replan,
            "predict_goal": self.predict_goal,
            **summarise(record, rate, self.max_speed),
            "final_goal_error_mm": 1000.0 * float(np.linalg.norm(final - record.goals[-1])),
            "shape_procrustes": procrustes(
                self.on_trajectory(trajectory, execution), trajectory.positions
            ),
            "static_duration_s": float(times[-1]),
        }
        execution.info = {
            **compare_paths(record.commanded, executed),
            **info,
            "online": online,
        }
        return execution

    def _reachable(self, ticks: Iterator[Tick]) -> Iterator[Tick]:
        """``ticks``, each command checked against the arm's reach before it is sent."""
        for tick in ticks:
            self.workspace.check(
                tick.command[None],
                self.plane.normal,
                self.registry_name,
                f"The re-planned path left the arm's reach at {tick.index / self.control_freq:.2f}"
                " s: move the goal less, or robot.origin towards the arm.",
            )
            yield tick

    @abstractmethod
    def _track_online(
        self, ticks: Iterator[Tick], static_path: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any], np.ndarray]:
        """Send each tick's command as it comes.

        Args:
            ticks: the control ticks, the start first.
            static_path: ``(m, 3)`` m, the plan for a goal that stays (to aim a camera).

        Returns:
            ``(executed (k, 3) m at the ticks, frames or None, info scalars, the pen's final
            position (3,) m once it has come to rest)``.
        """

    def plot(self, execution: Execution, path: Path, frame: ViewFrame | None = None) -> list[Path]:
        """The figures of :meth:`DrawingRobot.plot`, and ``replan.png`` beside them for an
        online run."""
        from lfdkit.robots.figures import plot_online

        written = super().plot(execution, path, frame)
        if execution.online is not None:
            replan = Path(path).with_name("replan.png")
            written.append(plot_online(self, execution, replan, frame))
        return written


def check_method(owner: str, method: object) -> Method:
    """``robot.replan`` checked where it enters (``owner``: ``"robot 'ur5e'"``)."""
    if method not in ("none", "affine", "dmp"):
        raise ConfigError(
            f"{owner}: replan = {method!r} should be none (execute the plan as it is), "
            "affine (re-map the rest of the path by a similarity every tick) or dmp (the peer)"
        )
    return method  # type: ignore[return-value]
