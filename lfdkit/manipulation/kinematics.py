"""Inverse kinematics of the UR5e's grip site, to check poses before the arm is sent there.

Damped least squares on MuJoCo's site Jacobian, in a private copy of the environment's data
(the simulation itself is not touched), with the joints kept inside their limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from lfdkit.manipulation import env as envs

#: A pose counts as reachable when inverse kinematics gets this close, m and rad.
POSITION_TOLERANCE = 0.005
ANGLE_TOLERANCE = np.radians(3.0)
#: The UR5e's reach from its shoulder joint, m (850 mm nominal, a little margin).
REACH = 0.87


@dataclass(frozen=True)
class Unreachable:
    """Why pose ``index`` cannot be reached: ``reason`` and the remaining errors."""

    index: int
    position: np.ndarray
    reason: str
    position_error: float
    angle_error: float


class Kinematics:
    """Inverse kinematics of the grip site of the UR5e in ``env`` (a robosuite environment)."""

    def __init__(self, env: Any) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = env.sim.model._model
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = env.sim.data.qpos
        robot = env.robots[0]
        self.qpos_ids = np.array(robot._ref_joint_pos_indexes)
        self.dof_ids = np.array(robot._ref_joint_vel_indexes)
        joints = [self.model.joint(name).id for name in robot.robot_joints]
        self.lower, self.upper = self.model.jnt_range[joints].T
        self.site = self.model.site(envs.GRIP_SITE).id
        self.shoulder = np.array(
            env.sim.data.body_xpos[env.sim.model.body_name2id("robot0_shoulder_link")]
        )

    def pose(self, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grip-site position ``(3,)`` m and rotation matrix ``(3, 3)`` at ``joints`` (6,)."""
        self.data.qpos[self.qpos_ids] = joints
        self._mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site].copy(), self.data.site_xmat[self.site].reshape(3, 3)

    def solve(
        self, position: np.ndarray, quat: np.ndarray, start: np.ndarray, iterations: int = 60
    ) -> tuple[np.ndarray, float, float]:
        """Joints ``(6,)`` rad that put the grip site at ``position`` m and ``quat`` xyzw,
        starting from ``start``; with the remaining position error m and angle error rad."""
        mujoco = self._mujoco
        target = Rotation.from_quat(quat)
        joints = np.array(start, dtype=float)
        jac_pos = np.zeros((3, self.model.nv))
        jac_rot = np.zeros((3, self.model.nv))
        position_error = angle_error = np.inf
        for _ in range(iterations):
            reached, rotation = self.pose(joints)
            error = np.concatenate(
                [position - reached, (target * Rotation.from_matrix(rotation).inv()).as_rotvec()]
            )
            position_error = float(np.linalg.norm(error[:3]))
            angle_error = float(np.linalg.norm(error[3:]))
            if position_error < 1e-4 and angle_error < 1e-3:
                break
            mujoco.mj_comPos(self.model, self.data)
            mujoco.mj_jacSite(self.model, self.data, jac_pos, jac_rot, self.site)
            jacobian = np.vstack([jac_pos, jac_rot])[:, self.dof_ids]
            damping = 1e-3
            step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + damping * np.eye(6), error)
            joints = np.clip(joints + np.clip(step, -0.3, 0.3), self.lower, self.upper)
        return joints, float(position_error), float(angle_error)

    def first_unreachable(
        self, positions: np.ndarray, quats: np.ndarray, start: np.ndarray
    ) -> Unreachable | None:
        """The first of the poses ``(T, 3)`` m, ``(T, 4)`` xyzw that the arm cannot reach from
        joints ``start`` (6,) going through the poses in order, or None if all can be."""
        joints = np.array(start, dtype=float)
        for index, (position, quat) in enumerate(zip(positions, quats, strict=True)):
            distance = float(np.linalg.norm(position - self.shoulder))
            if distance > REACH:
                return Unreachable(
                    index,
                    position,
                    f"{distance:.3f} m from the shoulder, beyond the UR5e's reach of {REACH} m",
                    distance - REACH,
                    float("nan"),
                )
            joints, position_error, angle_error = self.solve(position, quat, joints)
            if position_error > POSITION_TOLERANCE or angle_error > ANGLE_TOLERANCE:
                return Unreachable(
                    index,
                    position,
                    f"inverse kinematics within the joint limits stops "
                    f"{1000 * position_error:.1f} mm and {np.degrees(angle_error):.1f} deg off",
                    position_error,
                    angle_error,
                )
        return None
