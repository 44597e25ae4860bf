"""Execute a grip-site pose + gripper trajectory in robosuite and report the task's own check.

:func:`execute` resets the task at a seed, checks that every pose is reachable (before the arm
moves), resamples the trajectory at the control rate, and tracks it with the absolute OSC.
The poses are where the grip site should *be* at each time (a demonstration's ``eef_pos`` and
``eef_quat``, or a learner's output). robosuite's OSC makes the grip site a unit mass on a
spring, ``x'' = kp (u - x) - kd x'`` (kp = 150, kd = 2 sqrt(kp)), so it lags and rings behind
a moving set-point ``u``; each step therefore commands ``u = x_d + (x_d'' + kd x_d') / kp``
(the same for the orientation), which the grip site follows, shifted by the integral of the
remaining position error (the OSC can settle centimetres off next to objects). With
``as_setpoints=True`` the poses are sent as they are instead, which replays a recorded
episode's own commands (:func:`commands`) step for step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from lfdkit.manipulation import env as envs
from lfdkit.manipulation.episode import Episode, Recorder
from lfdkit.manipulation.kinematics import Kinematics, Unreachable
from lfdkit.manipulation.motion import STILL_SPEED, osc_setpoints


class UnreachablePoseError(ValueError):
    """A pose of the trajectory is out of the UR5e's reach; ``unreachable`` says which."""

    def __init__(self, unreachable: Unreachable, task: str) -> None:
        self.unreachable = unreachable
        super().__init__(
            f"execute({task}): pose {unreachable.index} at "
            f"{np.round(unreachable.position, 3).tolist()} m is not reachable: "
            f"{unreachable.reason}. Move the trajectory into the workspace, or pass "
            "check_reach=False to try anyway"
        )


@dataclass(frozen=True)
class ExecutionResult:
    """What an execution did.

    Attributes:
        success: robosuite's ``env._check_success()`` after the last step.
        times: ``(n,)`` s, the control steps (from 0).
        commanded_pos: ``(n, 3)`` m and ``commanded_quat`` ``(n, 4)`` xyzw, the trajectory
            resampled at the control rate (before any feedback shift).
        executed_pos: ``(n, 3)`` m and ``executed_quat`` ``(n, 4)`` xyzw, the grip site's pose
            at each step's time (before its command).
        joint_pos: ``(n, 6)`` rad at each step's time.
        position_error: ``(n,)`` m and ``angle_error`` ``(n,)`` rad, executed against the
            trajectory at the same time.
        episode: the full rollout as an :class:`Episode` (for writing it out).
        info: summary numbers (tracking RMS and maximum in mm and deg, wall time).
    """

    success: bool
    times: np.ndarray
    commanded_pos: np.ndarray
    commanded_quat: np.ndarray
    executed_pos: np.ndarray
    executed_quat: np.ndarray
    joint_pos: np.ndarray
    position_error: np.ndarray
    angle_error: np.ndarray
    episode: Episode
    info: dict[str, Any] = field(default_factory=dict)


def commands(episode: Episode) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(times, positions, quats, gripper)`` that an episode commanded (its actions), for
    :func:`execute` with ``as_setpoints=True``: a replay of exactly what was sent."""
    quats = Rotation.from_rotvec(episode.actions[:, 3:6]).as_quat()
    quats = envs.continuous_quats(quats)
    return episode.times, episode.actions[:, :3].copy(), quats, episode.gripper.copy()


def execute(
    task: str,
    seed: int,
    times: np.ndarray,
    positions: np.ndarray,
    quats: np.ndarray,
    gripper: np.ndarray,
    as_setpoints: bool = False,
    feedback_gain: float = 0.05,
    max_offset: float = 0.03,
    check_reach: bool = True,
    settle_s: float = 0.0,
    env: Any = None,
    frame_every: int = 0,
) -> ExecutionResult:
    """Reset ``task`` at env ``seed`` and track the grip-site trajectory.

    Args:
        task: "Lift", "Stack" or "Door".
        seed: the env seed (the object placement).
        times: ``(T,)`` s, increasing; resampled at the control rate (20 Hz) from times[0].
        positions: ``(T, 3)`` m, world frame.
        quats: ``(T, 4)`` xyzw (either sign; normalised here).
        gripper: ``(T,)`` 0 open .. 1 closed.
        as_setpoints: send each pose as the command of its own step, unshifted (a replay of
            :func:`commands`), instead of tracking the poses.
        feedback_gain: share of the position error added to the command's integral offset per
            step when tracking, while both the trajectory and the grip site are nearly still
            (a steady offset, as next to objects; integrating a moving lag makes it ring).
        max_offset: the most the integral offset may shift the command, m.
        check_reach: check every pose by inverse kinematics first; an unreachable one raises
            :class:`UnreachablePoseError` naming its index.
        settle_s: hold the last pose this long before robosuite's check.
        env: an environment of ``task`` from :func:`~lfdkit.manipulation.env.make_env` to
            reuse (reset here), else one is built.
        frame_every: keep an offscreen frame every this many steps in the episode's
            ``frames`` (0: none; the environment needs ``render=True``).
    """
    times, positions, quats, gripper = _checked(times, positions, quats, gripper)
    if env is None:
        env = envs.make_env(task, seed, render=frame_every > 0)
        observation = env._get_observations(force_update=True)
    else:
        observation = envs.reset_to_seed(env, seed)
    if check_reach:
        unreachable = Kinematics(env).first_unreachable(positions, quats, envs.joint_positions(env))
        if unreachable is not None:
            raise UnreachablePoseError(unreachable, task)
    grid, positions, quats, gripper = resample(times, positions, quats, gripper, envs.CONTROL_FREQ)
    n_steps = len(grid)
    n_settle = int(round(settle_s * envs.CONTROL_FREQ))
    if as_setpoints:
        setpoints, setpoint_quats, gain = positions, quats, 0.0
    else:
        setpoints, setpoint_quats = osc_setpoints(positions, quats, envs.CONTROL_FREQ)
        gain = feedback_gain
    recorder = Recorder(env, task, seed, observation, frame_every)
    offset = np.zeros(3)
    desired_speed = np.zeros(n_steps)
    if n_steps > 1:
        desired_speed = np.linalg.norm(np.gradient(positions, axis=0), axis=1) * envs.CONTROL_FREQ
    executed_pos, executed_quat, joints = [], [], []
    for k in range(n_steps + n_settle):
        reached, reached_quat = recorder.eef_pose()
        if k < n_steps:
            executed_pos.append(reached)
            executed_quat.append(reached_quat)
            joints.append(envs.joint_positions(env))
            speed = (
                np.inf if k == 0 else np.linalg.norm(reached - executed_pos[-2]) * envs.CONTROL_FREQ
            )
            if speed < STILL_SPEED and desired_speed[k] < STILL_SPEED:
                offset = offset + gain * (positions[k] - reached)
            norm = np.linalg.norm(offset)
            if norm > max_offset:
                offset *= max_offset / norm
        target = min(k, n_steps - 1)
        phase = "track" if k < n_steps else "settle"
        recorder.step(setpoints[target] + offset, setpoint_quats[target], gripper[target], phase)
    episode = recorder.episode({"as_setpoints": as_setpoints, "feedback_gain": gain})
    executed_pos_array, executed_quat_array = np.array(executed_pos), np.array(executed_quat)
    position_error = np.linalg.norm(executed_pos_array - positions, axis=1)
    angle_error = np.array([_angle(a, b) for a, b in zip(executed_quat_array, quats, strict=True)])
    info = {
        "tracking_rms_mm": float(1000 * np.sqrt(np.mean(position_error**2))),
        "tracking_max_mm": float(1000 * position_error.max()),
        "angle_rms_deg": float(np.degrees(np.sqrt(np.mean(angle_error**2)))),
        "angle_max_deg": float(np.degrees(angle_error.max())),
        "wall_s": episode.info["wall_s"],
    }
    return ExecutionResult(
        success=episode.success,
        times=grid - grid[0],
        commanded_pos=positions,
        commanded_quat=quats,
        executed_pos=executed_pos_array,
        executed_quat=executed_quat_array,
        joint_pos=np.array(joints),
        position_error=position_error,
        angle_error=angle_error,
        episode=episode,
        info=info,
    )


def resample(
    times: np.ndarray, positions: np.ndarray, quats: np.ndarray, gripper: np.ndarray, rate: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The trajectory at ``rate`` Hz from ``times[0]`` to ``times[-1]``: positions and the
    gripper interpolated linearly, orientations by slerp. Returns ``(grid, positions, quats,
    gripper)``."""
    n_steps = int(np.floor((times[-1] - times[0]) * rate + 1e-9)) + 1
    grid = times[0] + np.arange(n_steps) / rate
    if len(times) == 1:
        return grid, positions[:1].copy(), quats[:1].copy(), gripper[:1].copy()
    resampled_pos = np.column_stack([np.interp(grid, times, positions[:, i]) for i in range(3)])
    resampled_quat = envs.continuous_quats(Slerp(times, Rotation.from_quat(quats))(grid).as_quat())
    resampled_gripper = np.interp(grid, times, gripper)
    return grid, resampled_pos, resampled_quat, resampled_gripper


def _checked(
    times: np.ndarray, positions: np.ndarray, quats: np.ndarray, gripper: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    times = np.asarray(times, dtype=float)
    positions = np.asarray(positions, dtype=float)
    quats = np.asarray(quats, dtype=float)
    gripper = np.asarray(gripper, dtype=float)
    n_steps = len(times)
    shapes = {"positions": (n_steps, 3), "quats": (n_steps, 4), "gripper": (n_steps,)}
    for name, shape in shapes.items():
        value = {"positions": positions, "quats": quats, "gripper": gripper}[name]
        if value.shape != shape:
            raise ValueError(f"execute: {name} has shape {value.shape}, expected {shape}")
    if n_steps == 0 or np.any(np.diff(times) <= 0):
        raise ValueError("execute: times must be non-empty and strictly increasing (s)")
    norms = np.linalg.norm(quats, axis=1)
    if np.any(norms < 1e-6):
        raise ValueError(f"execute: quaternion {int(np.argmin(norms))} is zero; give xyzw")
    if np.any((gripper < 0) | (gripper > 1)):
        raise ValueError("execute: gripper must lie in [0, 1] (0 open .. 1 closed)")
    return times, positions, envs.continuous_quats(quats / norms[:, None]), gripper


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(2.0 * np.arccos(np.clip(abs(float(a @ b)), 0.0, 1.0)))


__all__ = [
    "ExecutionResult",
    "UnreachablePoseError",
    "commands",
    "execute",
    "resample",
]
