"""The drawing robots' figures: the drawn path and its tracking error (``robot.png``, camera
frames beside it) and, for an online run, the moving goal, the plans and the re-plan times
(``replan.png``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from lfdkit.atomic import atomic_path
from lfdkit.robots.base import Execution

if TYPE_CHECKING:
    from lfdkit.plotting import ViewFrame
    from lfdkit.robots._drawing import DrawingRobot


def _view(robot: DrawingRobot, frame: ViewFrame | None, world: np.ndarray) -> np.ndarray:
    """World paths ``(n, 3)`` m in ``frame`` (the run's figures' frame), else the robot's
    plane coordinates (dataset units)."""
    in_units = robot.plane.to_plane(world)
    return in_units[:, :2] if frame is None else frame.project(in_units)


def _label(left, frame: ViewFrame | None) -> None:
    names = frame.names if frame is not None else ("plane x (dataset units)", "plane y")
    left.set_xlabel(names[0])
    left.set_ylabel(names[1])


def plot_execution(
    robot: DrawingRobot, execution: Execution, path: Path, frame: ViewFrame | None = None
) -> list[Path]:
    """Draw ``robot``'s commanded and executed paths to ``path`` (a .png).

    Left: both paths in ``frame`` (the one ``overview.png`` draws them in; without it the
    robot's plane coordinates), dataset units; right: the tracking error over time. With
    camera frames, also writes ``<stem>_frames.png`` (a strip of up to 8) and ``<stem>.gif``
    (all of them) beside it. Returns the files written.
    """
    from lfdkit.plotting import pyplot

    plt = pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    commanded = _view(robot, frame, execution.commanded)
    executed = _view(robot, frame, execution.executed)
    error_mm = 1000.0 * np.linalg.norm(execution.executed - execution.commanded, axis=1)
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4.2))
    left.plot(commanded[:, 0], commanded[:, 1], "k--", lw=1.2, label="commanded")
    left.plot(executed[:, 0], executed[:, 1], "C3", lw=1.5, label="executed")
    left.plot(*commanded[0, :2], "go", label="start")
    left.set_aspect("equal", adjustable="datalim")
    _label(left, frame)
    left.legend(loc="best", fontsize=8)
    left.set_title(f"robot '{robot.registry_name}': drawn path")
    right.plot(execution.times, error_mm, "C3")
    right.set_xlabel("time (s)")
    right.set_ylabel("tracking error (mm)")
    rms = execution.info.get("tracking_rms_mm", float(np.sqrt(np.mean(error_mm**2))))
    right.set_title(f"tracking error (RMS {rms:.2f} mm)")
    figure.tight_layout()
    with atomic_path(path) as tmp:
        figure.savefig(tmp, dpi=120)
    plt.close(figure)
    written = [path]
    if execution.frames is not None and len(execution.frames):
        written += save_frames(execution.frames, execution.times[-1], path)
    return written


def save_frames(frames: np.ndarray, duration_s: float, path: Path) -> list[Path]:
    """Write a strip of up to 8 of ``frames`` ``(k, h, w, 3)`` uint8 and a GIF of all of them."""
    from PIL import Image

    chosen = np.linspace(0, len(frames) - 1, min(len(frames), 8)).round().astype(int)
    strip_path = path.with_name(f"{path.stem}_frames.png")
    Image.fromarray(np.concatenate(list(frames[chosen]), axis=1)).save(strip_path)
    gif_path = path.with_suffix(".gif")
    images = [Image.fromarray(frame) for frame in frames]
    frame_ms = max(int(1000.0 * duration_s / len(frames)), 20)
    images[0].save(gif_path, save_all=True, append_images=images[1:], duration=frame_ms, loop=0)
    return [strip_path, gif_path]


def plot_online(
    robot: DrawingRobot, execution: Execution, path: Path, frame: ViewFrame | None = None
) -> Path:
    """Left: the moving goal, a few successive plans and the executed path (plane
    coordinates, dataset units); right: the re-plan time of every tick (wall clock and CPU
    time). Returns ``path``."""
    from lfdkit.plotting import pyplot

    plt = pyplot()
    record = execution.online
    assert record is not None
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4.2))
    goals = _view(robot, frame, record.goals)
    executed = _view(robot, frame, execution.executed)
    for number, (_tick, plan) in enumerate(record.plans):
        points = _view(robot, frame, plan)
        label = "plans (every few ticks)" if number == 0 else None
        left.plot(points[:, 0], points[:, 1], color="0.6", lw=0.8, ls="--", label=label)
        left.plot(*points[0, :2], ".", color="0.4", ms=4)
    left.plot(executed[:, 0], executed[:, 1], "C3", lw=1.5, label="executed")
    left.plot(goals[:, 0], goals[:, 1], "C0", lw=1.2, label="goal")
    left.plot(*goals[-1, :2], "C0o", ms=5)
    left.plot(*executed[0, :2], "go", label="start")
    left.set_aspect("equal", adjustable="datalim")
    _label(left, frame)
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
