"""The ``ur5e`` robot: a simulated UR5e (robosuite 1.5.2, MuJoCo) drawing the trajectory.

Needs the ``sim`` extra (``pip install -e '.[sim]'``). The trajectory is mapped onto the drawing
plane and checked against the arm's reach (:mod:`lfdkit.robots._drawing`), then the arm moves
to the start, holds it for ``settle_s`` and tracks the timed path with absolute end-effector
pose control, the pen held perpendicular to the plane. The pen tip's path is read at every
control step.

robosuite's OSC servoes to the set-point with zero target velocity, so on a moving set-point it
lags by ``2 * damping_ratio / sqrt(kp)`` seconds and cuts bends by ``acceleration / kp``. With
``feedforward`` the set-point is shifted by these amounts (:meth:`Ur5eRobot.setpoints`); the
commanded path that is reported and scored stays the planned one.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Container, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.generalisers.replan import PREVIEW_TICKS
from lfdkit.registry import ROBOTS
from lfdkit.robots.base import Execution
from lfdkit.robots.online import OnlineConfig, ReplanningRobot, Tick
from lfdkit.schema import param
from lfdkit.types import Demonstration


@dataclass(frozen=True)
class Ur5eConfig(OnlineConfig):
    kp: float = param(2000.0, "OSC stiffness (position and orientation), 1/s^2", gt=0, le=5000)
    damping_ratio: float = param(
        1.5, "OSC damping ratio; above 1 because the simulated loop rings at 1", gt=0, le=5
    )
    feedforward: bool = param(
        True, "lead the set-point by the controller's lag (see the module docstring)"
    )
    settle_s: float = param(
        0.5, "seconds the pen holds the start before drawing (and, online, the last command)", ge=0
    )
    camera_frames: int = param(
        16, "offscreen frames over the drawing (0: no rendering, no OpenGL needed)", ge=0
    )
    frame_size: list[int] = param(
        (480, 360), "[width, height] of a frame, pixels", ge=16, each=True
    )
    camera_view: list[float] = param(
        (220.0, -50.0, 0.7),
        "[azimuth, elevation, distance] (deg, deg, m) of the camera, which looks at the drawn "
        "path's middle (drawn a little towards the arm's shoulder) from at least 3 times the "
        "path's size, from the side away from the arm so that it does not hide the drawing",
    )

    def check(self) -> None:
        super().check()
        if len(self.frame_size) != 2 or len(self.camera_view) != 3:
            self.fail(
                "frame_size needs [width, height] >= 16 pixels and camera_view "
                f"[azimuth, elevation, distance]; got {list(self.frame_size)} and "
                f"{list(self.camera_view)}"
            )


@ROBOTS.register("ur5e", Ur5eConfig)
class Ur5eRobot(ReplanningRobot):
    """A UR5e in robosuite drawing on a plane above its table (parameters: :class:`Ur5eConfig`)."""

    config: Ur5eConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self._sim: Any = None  # built on first use: importing robosuite takes seconds

    @property
    def sim(self) -> Any:
        """The simulated cell (:class:`lfdkit.robots._ur5e_sim.Ur5eSim`), built on first use."""
        if self._sim is None:
            from lfdkit.robots._ur5e_sim import Ur5eSim

            self._sim = Ur5eSim(self.control_freq, self.config.kp, self.config.damping_ratio)
        return self._sim

    def execute(self, trajectory: Demonstration) -> Execution:
        """:meth:`ReplanningRobot.execute`, with the arm's measured joint angles at every
        executed sample (``Execution.joints``, rad; ``lfdkit export`` writes them)."""
        execution = super().execute(trajectory)
        joints = self.sim.last_joints
        if len(joints) == len(execution.executed):
            execution.joints, execution.joint_names = joints, list(self.sim.joint_names)
        return execution

    def setpoints(self, times: np.ndarray, commanded: np.ndarray) -> np.ndarray:
        """The ``(m, 3)`` positions sent at ``times`` to follow ``commanded`` ``(m, 3)`` m.

        With ``feedforward``: ``p + 2 * damping_ratio / sqrt(kp) * v + a / kp``, the set-point
        for which the controller's ideal closed loop (``a = kp (s - p) - kd v``) follows
        ``p(t)`` exactly, taken half a control step ahead because each set-point is held for a
        step.
        """
        if not self.config.feedforward:
            return commanded
        step = 1.0 / self.control_freq
        velocity = np.gradient(commanded, step, axis=0)
        acceleration = np.gradient(velocity, step, axis=0)
        lag_s = 2.0 * self.config.damping_ratio / np.sqrt(self.config.kp)
        ideal = commanded + lag_s * velocity + acceleration / self.config.kp
        ahead = np.minimum(times + 0.5 * step, times[-1])
        return np.stack([np.interp(ahead, times, ideal[:, d]) for d in range(3)], axis=1)

    def _camera(self, path: np.ndarray) -> Any:
        """A :class:`~lfdkit.robots._ur5e_sim.Camera` looking at ``path`` ``(m, 3)`` m, or None
        without frames."""
        if not self.config.camera_frames:
            return None
        from lfdkit.robots._ur5e_sim import Camera

        low, high = path.min(axis=0), path.max(axis=0)
        azimuth, elevation, distance = self.config.camera_view
        view = (azimuth, elevation, max(distance, 3.0 * float(np.max(high - low))))
        lookat = 0.85 * (0.5 * (low + high)) + 0.15 * np.asarray(self.workspace.shoulder)
        return Camera(self.sim.model, self.config.frame_size, lookat, view)

    def _draw(
        self,
        setpoints: Iterable[tuple[np.ndarray, np.ndarray | None]],
        start: np.ndarray,
        path: np.ndarray,
        frame_steps: Container[int],
    ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any]]:
        """Move to ``start`` ``(3,)`` m, settle, and send ``setpoints`` (see
        :meth:`Ur5eSim.follow`) with a camera over ``path`` ``(m, 3)`` m.

        Returns ``(executed (k, 3) m, frames or None, timing info)``.
        """
        from lfdkit.robots._ur5e_sim import pen_rotvec

        started = time.perf_counter()
        sim = self.sim
        self._rotvec = pen_rotvec(sim.home_rotation, self.plane.normal)
        sim.move_to(
            start, self._rotvec, self.max_speed, self.max_acceleration, self.config.settle_s
        )
        camera = self._camera(path)
        substeps_before = sim.n_substeps
        drawing_started = time.perf_counter()
        try:
            executed, frames, tilt = sim.follow(setpoints, self._rotvec, camera, frame_steps)
        finally:
            if camera is not None:
                camera.close()
        drawing_s = time.perf_counter() - drawing_started
        render_s = camera.render_s if camera is not None else 0.0
        duration_s = (len(executed) - 1) / self.control_freq
        info = {
            "duration_s": duration_s,
            "pen_tilt_max_deg": tilt,
            "wall_s": time.perf_counter() - started,
            "sim_wall_s": drawing_s - render_s,
            "render_s": render_s,
            "sim_steps_per_s": (sim.n_substeps - substeps_before) / (drawing_s - render_s),
            "realtime_factor": duration_s / (drawing_s - render_s),
            "env_create_s": sim.create_s,
        }
        return executed, frames, info

    def _track(
        self, times: np.ndarray, commanded: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any]]:
        frame_steps = np.linspace(0, len(times) - 1, self.config.camera_frames).round().astype(int)
        setpoints = zip(self.setpoints(times, commanded), itertools.repeat(None))
        return self._draw(setpoints, commanded[0], commanded, set(frame_steps.tolist()))

    def _track_online(
        self, ticks: Iterator[Tick], static_path: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any], np.ndarray]:
        ticks = iter(ticks)
        first = next(ticks)
        every = (
            max(1, len(static_path) // self.config.camera_frames)
            if self.config.camera_frames
            else 1
        )
        history = [first.command, first.command]  # the pen rests at the start before tick 0
        window_times = np.arange(3 + PREVIEW_TICKS) / self.control_freq

        def setpoints() -> Iterator[tuple[np.ndarray, np.ndarray | None]]:
            for tick in itertools.chain([first], ticks):
                window = np.vstack([history[-2], history[-1], tick.command, tick.preview])
                history.append(tick.command)
                yield self.setpoints(window_times, window)[2], tick.goal

        executed, frames, info = self._draw(
            setpoints(), first.command, static_path, range(0, 2**62, every)
        )
        for _ in range(int(round(self.config.settle_s * self.control_freq))):
            self.sim.command(history[-1], self._rotvec)
        return executed, frames, info, self.sim.pen_pose()[0]
