"""Closed-loop Cartesian moves of the grip site under robosuite's absolute OSC.

A :class:`Driver` turns pose waypoints into control steps: a minimum-jerk path (optionally
bowed sideways) from where it last commanded to the waypoint, then holding the waypoint until
the *reached* pose is within tolerance. robosuite's OSC makes the grip site a unit mass on a
spring (``x'' = kp (u - x) - kd x'``), which lags and rings behind a moving set-point, so a
path is sent as the set-points that make the grip site follow it (:func:`osc_setpoints`).
Next to objects the OSC can settle centimetres off its goal, so while holding, the command is
shifted by the integral of the remaining error, as a PI controller would.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from lfdkit.manipulation import env as envs
from lfdkit.manipulation.episode import Recorder

#: World z axis.
UP = np.array([0.0, 0.0, 1.0])


def top_down_quat(closing_yaw: float, tilt: np.ndarray | None = None) -> np.ndarray:
    """``xyzw`` quaternion of the grip site pointing straight down with the fingers closing
    along the horizontal direction at ``closing_yaw`` rad (the site's x axis), optionally
    rotated by the rotation vector ``tilt`` (world frame) after that."""
    cos, sin = np.cos(closing_yaw), np.sin(closing_yaw)
    matrix = np.array([[cos, sin, 0.0], [sin, -cos, 0.0], [0.0, 0.0, -1.0]])
    rotation = Rotation.from_matrix(matrix)
    if tilt is not None:
        rotation = Rotation.from_rotvec(tilt) * rotation
    return np.asarray(rotation.as_quat())


def yaw_of(quat: np.ndarray) -> float:
    """Angle rad of a frame's x axis about world z (an object's yaw)."""
    x_axis = Rotation.from_quat(quat).as_matrix()[:, 0]
    return float(np.arctan2(x_axis[1], x_axis[0]))


def closing_yaw(quat: np.ndarray) -> float:
    """Angle rad about world z of the grip site's closing axis (its x axis)."""
    return yaw_of(quat)


def nearest_equivalent(angle: float, reference: float, period: float) -> float:
    """``angle + k * period`` nearest ``reference``."""
    return float(angle + period * np.round((reference - angle) / period))


def quat_angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle rad between two rotations given as ``xyzw`` quaternions."""
    return float(2.0 * np.arccos(np.clip(abs(float(np.dot(a, b))), 0.0, 1.0)))


def minimum_jerk_phase(s: np.ndarray) -> np.ndarray:
    """The minimum-jerk profile 10s^3 - 15s^4 + 6s^5 of progress ``s`` in [0, 1]."""
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def minimum_jerk(n_steps: int) -> np.ndarray:
    """``(n_steps,)`` path phases in ``(0, 1]``: :func:`minimum_jerk_phase` of even steps."""
    return minimum_jerk_phase(np.arange(1, n_steps + 1) / n_steps)


#: robosuite's OSC stiffness (the UR5e's default ``kp``) and damping ``2 sqrt(kp)``.
OSC_KP = 150.0
OSC_KD = 2.0 * np.sqrt(OSC_KP)
#: The most the feed-forward may move a set-point from its pose, m and rad.
MAX_FEEDFORWARD = 0.15


def osc_setpoints(
    positions: np.ndarray, quats: np.ndarray, rate: float
) -> tuple[np.ndarray, np.ndarray]:
    """Set-points ``(n, 3)`` m and ``(n, 4)`` xyzw for robosuite's OSC that make the grip site
    follow ``positions`` and ``quats`` sampled at ``rate`` Hz: ``x_d + (x_d'' + kd x_d') / kp``
    with finite-difference velocities and accelerations, limited to :data:`MAX_FEEDFORWARD`.
    The set-point of step k is for the pose one step later (the OSC acts over the step)."""
    ahead = np.concatenate([positions[1:], positions[-1:]])
    velocity = np.gradient(ahead, 1.0 / rate, axis=0)
    acceleration = np.gradient(velocity, 1.0 / rate, axis=0)
    lead = _limited((acceleration + OSC_KD * velocity) / OSC_KP)
    rotations = Rotation.from_quat(np.concatenate([quats[1:], quats[-1:]]))
    steps = (rotations[1:] * rotations[:-1].inv()).as_rotvec() * rate
    angular = np.concatenate([steps, steps[-1:]])
    angular_acceleration = np.gradient(angular, 1.0 / rate, axis=0)
    turn = _limited((angular_acceleration + OSC_KD * angular) / OSC_KP)
    setpoint_quats = (Rotation.from_rotvec(turn) * rotations).as_quat()
    return ahead + lead, envs.continuous_quats(setpoint_quats)


def _limited(vectors: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(vectors, axis=1, keepdims=True)
    return vectors * np.minimum(1.0, MAX_FEEDFORWARD / np.maximum(norms, 1e-12))


#: Grip-site speed m/s under which a hold counts the remaining error as a steady offset.
STILL_SPEED = 0.02


@dataclass
class Tolerance:
    """When a hold counts as reached: position error m, orientation error rad, and the most
    control steps to hold for."""

    position: float = 0.004
    angle: float = 0.05
    budget: int = 40


class Driver:
    """Sends grip-site waypoints through a :class:`Recorder`, checking the reached pose.

    Args:
        recorder: records and steps the environment.
        speed: duration scale of every move (1 nominal, above 1 slower).
        integral_gain: share of the remaining position error added to the command per step.
        max_offset: the most the command may be shifted from the goal, m.
    """

    def __init__(
        self,
        recorder: Recorder,
        speed: float = 1.0,
        integral_gain: float = 0.08,
        max_offset: float = 0.05,
    ) -> None:
        self.recorder = recorder
        self.speed = speed
        self.integral_gain = integral_gain
        self.max_offset = max_offset
        self.goal_pos, self.goal_quat = recorder.eef_pose()
        self.offset = np.zeros(3)
        self.gripper = 0.0
        self.phase = ""
        #: One entry per move: its phase, whether it was reached and the errors (mm, deg).
        self.log: list[dict] = []

    @property
    def env(self):  # noqa: ANN201 - a robosuite environment
        return self.recorder.env

    def reached(self) -> tuple[float, float]:
        """Position error m and orientation error rad of the reached pose from the goal."""
        position, quat = self.recorder.eef_pose()
        return float(np.linalg.norm(self.goal_pos - position)), quat_angle(self.goal_quat, quat)

    def move(
        self,
        position: np.ndarray,
        quat: np.ndarray | None = None,
        duration_s: float = 1.0,
        bow: float = 0.0,
        tolerance: Tolerance | None = None,
        keep_offset: bool = False,
        vertical_share: float = 1.0,
    ) -> bool:
        """A minimum-jerk move of the goal to ``position`` ``(3,)`` m and ``quat`` (xyzw;
        unchanged if None) over ``duration_s`` x speed, bowed sideways by ``bow`` m at its
        middle, then a hold until reached (:meth:`hold`). The vertical part of the move takes
        only the first ``vertical_share`` of the time (up first, then over). The integral
        offset of the last hold is faded out along the move unless ``keep_offset``. Returns
        whether it was reached."""
        start_pos, start_quat = self.goal_pos.copy(), self.goal_quat.copy()
        end_quat = start_quat if quat is None else envs.same_hemisphere(quat, start_quat)
        slerp = Slerp([0.0, 1.0], Rotation.from_quat([start_quat, end_quat]))
        sideways = _sideways(np.asarray(position) - start_pos)
        n_steps = max(1, int(round(duration_s * self.speed * envs.CONTROL_FREQ)))
        displacement = np.asarray(position) - start_pos
        phases = minimum_jerk(n_steps)
        vertical = minimum_jerk(max(1, int(round(vertical_share * n_steps))))
        vertical = np.concatenate([vertical, np.ones(n_steps - len(vertical))])
        path = start_pos + phases[:, None] * displacement
        path[:, 2] = start_pos[2] + vertical * displacement[2]
        path += bow * np.sin(np.pi * phases)[:, None] * sideways
        quats = envs.continuous_quats(slerp(phases).as_quat())
        self.follow(path, quats, keep_offset=keep_offset)
        self.goal_pos = np.asarray(position, dtype=float).copy()
        self.goal_quat = end_quat
        if tolerance is None:
            tolerance = Tolerance()
        reached = self.hold(tolerance)
        position_error, angle_error = self.reached()
        self.log.append(
            {
                "phase": self.phase,
                "reached": reached,
                "error_mm": round(1000 * position_error, 1),
                "error_deg": round(float(np.degrees(angle_error)), 1),
            }
        )
        return reached

    def follow(
        self, positions: np.ndarray, quats: np.ndarray | None = None, keep_offset: bool = False
    ) -> None:
        """Take the grip site along ``positions`` ``(n, 3)`` m and, if given, ``quats``
        ``(n, 4)`` xyzw, one per control step (else the orientation is kept), sending the
        set-points that make it follow them (:func:`osc_setpoints`) and fading out the
        integral offset unless ``keep_offset``."""
        positions = np.asarray(positions, dtype=float)
        if quats is None:
            quats = np.tile(self.goal_quat, (len(positions), 1))
        quats = envs.continuous_quats(np.vstack([self.goal_quat, quats]))
        setpoints, setpoint_quats = osc_setpoints(
            np.vstack([self.goal_pos, positions]), quats, envs.CONTROL_FREQ
        )
        start_offset = self.offset.copy()
        for k, position in enumerate(positions):
            self.goal_pos, self.goal_quat = position.copy(), quats[k + 1]
            if not keep_offset:
                self.offset = (1.0 - (k + 1) / len(positions)) * start_offset
            self.recorder.step(
                setpoints[k] + self.offset, setpoint_quats[k], self.gripper, self.phase
            )

    def hold(self, tolerance: Tolerance, integrate: bool = True) -> bool:
        """Hold the goal until the reached pose is within ``tolerance`` (at most its budget of
        steps), shifting the command by the error's integral if ``integrate``. The error is
        integrated only while the grip site is nearly still (under :data:`STILL_SPEED`): a
        lag that is still closing would wind the integral up and make the hold ring."""
        previous = None
        for _ in range(tolerance.budget):
            position, quat = self.recorder.eef_pose()
            error = self.goal_pos - position
            if np.linalg.norm(error) < tolerance.position and (
                quat_angle(self.goal_quat, quat) < tolerance.angle
            ):
                return True
            speed = (
                np.inf
                if previous is None
                else float(np.linalg.norm(position - previous)) * envs.CONTROL_FREQ
            )
            previous = position
            if integrate and speed < STILL_SPEED:
                self.offset = self.offset + self.integral_gain * error
                norm = np.linalg.norm(self.offset)
                if norm > self.max_offset:
                    self.offset *= self.max_offset / norm
            self._send()
        position_error, angle_error = self.reached()
        return position_error < tolerance.position and angle_error < tolerance.angle

    def relax(self, duration_s: float) -> None:
        """Make the reached pose the goal (no offset) and hold it ``duration_s``: what was
        pressed against stops being pressed."""
        self.goal_pos, self.goal_quat = self.recorder.eef_pose()
        self.offset = np.zeros(3)
        self.wait(duration_s)

    def wait(self, duration_s: float) -> None:
        """Keep sending the same command for ``duration_s`` (not scaled by speed)."""
        for _ in range(int(round(duration_s * envs.CONTROL_FREQ))):
            self._send()

    def grip(self, closed: float, duration_s: float, ramp_s: float = 0.0) -> None:
        """Command the gripper to ``closed`` (0 open .. 1 closed), ramping the command over the
        first ``ramp_s`` (a gentle release), and hold still ``duration_s`` in all."""
        start = self.gripper
        n_ramp = int(round(ramp_s * envs.CONTROL_FREQ))
        for k in range(n_ramp):
            self.gripper = start + (float(closed) - start) * (k + 1) / n_ramp
            self._send()
        self.gripper = float(closed)
        self.wait(max(0.0, duration_s - n_ramp / envs.CONTROL_FREQ))

    def _send(self) -> None:
        self.recorder.step(self.goal_pos + self.offset, self.goal_quat, self.gripper, self.phase)


def _sideways(displacement: np.ndarray) -> np.ndarray:
    """Unit horizontal direction perpendicular to ``displacement`` (world y if vertical)."""
    side = np.cross(UP, displacement)
    norm = np.linalg.norm(side)
    return side / norm if norm > 1e-9 else np.array([0.0, 1.0, 0.0])
