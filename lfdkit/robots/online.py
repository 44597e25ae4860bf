"""The drawing robots' online mode (``robot.replan``): execute while the goal moves.

:class:`ReplanningRobot` is the ``kinematic`` and ``ur5e`` robots' base: with ``replan`` set it
ticks a re-planner of :mod:`lfdkit.robots.replan` at the control rate, checks every command
against the arm's reach before it is sent, and scores the run (``robot.online.*`` in
``metrics.json``, ``figures/replan.png``).
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from lfdkit.atomic import atomic_path
from lfdkit.errors import ConfigError
from lfdkit.robots._drawing import DrawingConfig, DrawingRobot, compare_paths
from lfdkit.robots.base import Execution
from lfdkit.robots.replan import (
    DmpReplanner,
    GoalMotion,
    GoalSource,
    OnlineRecord,
    OnlineRun,
    Replanner,
    SimilarityReplanner,
    Tick,
)
from lfdkit.schema import param
from lfdkit.types import Demonstration

Method = Literal["none", "affine", "dmp"]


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

    @property
    def replan(self) -> Method:
        return self.config.replan  # type: ignore[return-value]

    @property
    def predict_goal(self) -> bool:
        return self.config.predict_goal

    @property
    def motion(self) -> GoalMotion:
        """The scripted goal motion of the ``goal_*`` parameters."""
        return self.config.motion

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

    def plot(self, execution: Execution, path: Path) -> list[Path]:
        """The figures of :meth:`DrawingRobot.plot`, and ``replan.png`` beside them for an
        online run."""
        written = super().plot(execution, path)
        if execution.online is not None:
            written.append(plot_online(self, execution, Path(path).with_name("replan.png")))
        return written


def plot_online(robot: DrawingRobot, execution: Execution, path: Path) -> Path:
    """Left: the moving goal, a few successive plans and the executed path (plane
    coordinates, dataset units); right: the re-plan time of every tick (wall clock and CPU
    time). Returns ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    record = execution.online
    assert record is not None
    to_plane = robot.plane.to_plane
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4.2))
    goals, executed = to_plane(record.goals), to_plane(execution.executed)
    for number, (_tick, plan) in enumerate(record.plans):
        points = to_plane(plan)
        label = "plans (every few ticks)" if number == 0 else None
        left.plot(points[:, 0], points[:, 1], color="0.6", lw=0.8, ls="--", label=label)
        left.plot(*points[0, :2], ".", color="0.4", ms=4)
    left.plot(executed[:, 0], executed[:, 1], "C3", lw=1.5, label="executed")
    left.plot(goals[:, 0], goals[:, 1], "C0", lw=1.2, label="goal")
    left.plot(*goals[-1, :2], "C0o", ms=5)
    left.plot(*executed[0, :2], "go", label="start")
    left.set_aspect("equal", adjustable="datalim")
    left.set_xlabel("plane x (dataset units)")
    left.set_ylabel("plane y (dataset units)")
    left.legend(loc="best", fontsize=8)
    online = execution.info.get("online", {})
    left.set_title(
        f"{record.method}: goal error {online.get('final_goal_error_mm', float('nan')):.2f} mm, "
        f"shape {online.get('shape_procrustes', float('nan')):.3f}"
    )
    right.plot(record.times[1:], 1000.0 * record.replan_s, "C2", lw=1.0, label="wall clock")
    right.plot(record.times[1:], 1000.0 * record.replan_cpu_s, "C1", lw=1.0, label="CPU time")
    right.set_xlabel("time (s)")
    right.set_ylabel("re-plan time (ms)")
    right.legend(loc="best", fontsize=8)
    right.set_title(
        f"re-plan per tick: p99 {online.get('replan_ms_p99', float('nan')):.3f} ms "
        f"(CPU {online.get('replan_cpu_ms_p99', float('nan')):.3f} ms)"
    )
    figure.tight_layout()
    with atomic_path(path) as tmp:
        figure.savefig(tmp, dpi=120)
    plt.close(figure)
    return path


def check_method(owner: str, method: object) -> Method:
    """``robot.replan`` checked where it enters (``owner``: ``"robot 'ur5e'"``)."""
    if method not in ("none", "affine", "dmp"):
        raise ConfigError(
            f"{owner}: replan = {method!r} should be none (execute the plan as it is), "
            "affine (re-map the rest of the path by a similarity every tick) or dmp (the peer)"
        )
    return method  # type: ignore[return-value]
