"""One manipulation episode as per-control-step arrays, and the recorder that fills it.

Step ``t`` holds what was observed *before* the ``t``-th action and that action (robomimic's
convention: ``obs[t]``, ``actions[t]``, then ``rewards[t]`` and ``dones[t]`` after it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfdkit.manipulation import env as envs

#: How far robosuite's Robotiq 2F-85 command moves per control step (in [-1, 1]).
GRIPPER_STEP = 0.2


@dataclass(frozen=True)
class Episode:
    """A recorded (or replayed) episode of ``task`` at env ``seed``, ``T`` control steps.

    Attributes:
        times: ``(T,)`` s from 0, one per control step (1 / control_freq apart).
        eef_pos: ``(T, 3)`` m, the grip site's world position.
        eef_quat: ``(T, 4)`` the grip site's ``xyzw`` unit quaternion, sign-continuous.
        gripper: ``(T,)`` the commanded gripper, 0 open .. 1 closed.
        gripper_qpos: ``(T, k)`` rad, the gripper joints (``k = 6`` for the Robotiq 2F-85).
        joint_pos: ``(T, 6)`` rad, the arm's joints.
        actions: ``(T, 7)`` the env actions: grip-site position m, rotation vector rad (world
            frame, continuous along the episode), gripper command in ``[-1, 1]``.
        object_poses: name -> ``(T, 7)`` world position m and ``xyzw`` quaternion
            (see :func:`lfdkit.manipulation.env.object_poses`).
        success: robosuite's ``env._check_success()`` after the last action.
        rewards: ``(T,)`` robosuite's sparse reward after each action.
        states: ``(T, n)`` MuJoCo's flattened state (time, qpos, qvel) before each action, or
            None.
        observations: robosuite's low-dimensional observations under robomimic's names, each
            ``(T, ...)`` (empty when not recorded).
        phases: ``(T,)`` the demonstrator's phase name at each step ("" when none).
        info: anything else worth keeping (the variation drawn, wall time, ...), JSON-able.
        model_xml: the MuJoCo model (MJCF) the episode ran in, as robomimic keeps it, or None.
        frames: ``(k, h, w, 3)`` uint8 upright offscreen frames taken along the episode (for a
            video), or None.
    """

    task: str
    seed: int
    times: np.ndarray
    eef_pos: np.ndarray
    eef_quat: np.ndarray
    gripper: np.ndarray
    gripper_qpos: np.ndarray
    joint_pos: np.ndarray
    actions: np.ndarray
    object_poses: dict[str, np.ndarray]
    success: bool
    rewards: np.ndarray
    states: np.ndarray | None = None
    observations: dict[str, np.ndarray] = field(default_factory=dict)
    phases: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)
    model_xml: str | None = None
    frames: np.ndarray | None = None

    def __post_init__(self) -> None:
        envs.check_task(self.task)
        n_steps = len(self.times)
        expected = {
            "eef_pos": (n_steps, 3),
            "eef_quat": (n_steps, 4),
            "gripper": (n_steps,),
            "joint_pos": (n_steps, 6),
            "actions": (n_steps, 7),
            "rewards": (n_steps,),
        }
        for name, shape in expected.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(
                    f"Episode: {name} has shape {np.shape(getattr(self, name))}, expected "
                    f"{shape} ({n_steps} steps, from times)"
                )
        arrays = {"gripper_qpos": self.gripper_qpos, **self.observations}
        arrays.update({f"object_poses[{k}]": v for k, v in self.object_poses.items()})
        if self.states is not None:
            arrays["states"] = self.states
        if self.phases is not None:
            arrays["phases"] = self.phases
        for name, array in arrays.items():
            if len(array) != n_steps:
                raise ValueError(f"Episode: {name} has {len(array)} steps, expected {n_steps}")
        for name, pose in self.object_poses.items():
            if np.shape(pose)[1:] != (7,):
                raise ValueError(f"Episode: object_poses[{name}] must be (T, 7) pos + xyzw")
        norms = np.linalg.norm(self.eef_quat, axis=1)
        if n_steps and not np.allclose(norms, 1.0, atol=1e-4):
            raise ValueError("Episode: eef_quat rows must be unit quaternions (xyzw)")

    @property
    def n_steps(self) -> int:
        return len(self.times)


def rotvec_from_quat(quat: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
    """Rotation vector ``(3,)`` rad of an ``xyzw`` quaternion without choosing its sign: the
    angle runs over ``[0, 2 pi)``, so a sign-continuous quaternion sequence gives a continuous
    sequence of rotation vectors (scipy's ``as_rotvec`` folds the angle into ``[0, pi]`` and
    jumps at a half turn, which is where a gripper pointing down sits). With ``reference``
    the quaternion is first put on its side (:func:`~lfdkit.manipulation.env.same_hemisphere`).
    """
    quat = envs.same_hemisphere(quat, reference)
    sine = float(np.linalg.norm(quat[:3]))
    if sine < 1e-12:
        return np.zeros(3)
    angle = 2.0 * np.arctan2(sine, quat[3])
    return quat[:3] / sine * angle


def gripper_action(env: Any, level: float) -> float:
    """The env's gripper action (-1, 0 or +1) that drives robosuite's Robotiq 2F-85 towards
    the closure ``level`` (0 open .. 1 closed).

    robosuite ramps the gripper's command by 0.2 per step in the direction of the action's
    sign and keeps it where it is for 0, so a closure level between open and closed is held
    by stepping until the command is there, then sending 0. A grasp held at full closure
    creeps until the finger linkage gives way (about 2.5 s) and drops what it holds.
    """
    current = float(env.robots[0].gripper["right"].current_action[0])
    difference = (2.0 * float(level) - 1.0) - current
    if abs(difference) < GRIPPER_STEP / 2:
        return 0.0
    return float(np.sign(difference))


class Recorder:
    """Steps a robosuite environment and records each control step as :class:`Episode` rows.

    Args:
        env: an environment from :func:`lfdkit.manipulation.env.make_env`, just reset.
        task: its task name.
        seed: the seed it was reset at.
        observation: the observation the reset returned.
        frame_every: keep an upright offscreen frame every ``frame_every`` steps (0: none; the
            environment needs ``render=True``).
    """

    def __init__(
        self,
        env: Any,
        task: str,
        seed: int,
        observation: dict[str, np.ndarray],
        frame_every: int = 0,
    ) -> None:
        self.env, self.task, self.seed = env, envs.check_task(task), seed
        self.observation = observation
        self.frame_every = frame_every
        self.frames: list[np.ndarray] = []
        self.rows: dict[str, list[Any]] = {}
        self.poses: dict[str, list[np.ndarray]] = {}
        self.obs_rows: dict[str, list[np.ndarray]] = {}
        self._last_quats: dict[str, np.ndarray] = {}
        self._last_command: np.ndarray | None = None
        self.started = time.perf_counter()

    @property
    def n_steps(self) -> int:
        return len(self.rows.get("gripper", []))

    def eef_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The grip site's position ``(3,)`` m and sign-continuous quaternion ``(4,)`` now."""
        position, quat = envs.eef_pose(self.env)
        return position, self._continuous("eef", quat)

    def step(self, position: np.ndarray, quat: np.ndarray, gripper: float, phase: str = "") -> None:
        """Record the state now, then send one action: the grip site to ``position`` ``(3,)`` m
        and ``quat`` ``(4,)`` xyzw, the gripper to ``gripper`` (0 open .. 1 closed)."""
        env = self.env
        if self.frame_every and self.n_steps % self.frame_every == 0:
            self.frames.append(envs.render_frame(env))
        eef_position, eef_quat = self.eef_pose()
        command = envs.same_hemisphere(np.asarray(quat, dtype=float), self._last_command)
        self._last_command = command
        rotvec = rotvec_from_quat(command)
        action = np.concatenate([position, rotvec, [gripper_action(env, gripper)]])
        self._append("eef_pos", eef_position)
        self._append("eef_quat", eef_quat)
        self._append("gripper", float(gripper))
        self._append("gripper_qpos", envs.gripper_qpos(env))
        self._append("joint_pos", envs.joint_positions(env))
        self._append("actions", action)
        self._append("states", np.array(env.sim.get_state().flatten()))
        self._append("phases", phase)
        for name, pose in envs.object_poses(env).items():
            pose[3:] = self._continuous(name, pose[3:])
            self.poses.setdefault(name, []).append(pose)
        for key, value in envs.low_dim_observations(self.observation).items():
            if key.endswith("quat") or key.endswith("quat_site"):
                value = self._continuous(f"obs:{key}", value)
            self.obs_rows.setdefault(key, []).append(value)
        self.observation, reward, _, _ = env.step(action)
        self._append("rewards", float(reward))

    def episode(self, info: dict[str, Any] | None = None) -> Episode:
        """The steps recorded so far, with robosuite's success check now."""
        rows = {k: np.array(v) for k, v in self.rows.items()}
        n_steps = len(rows["gripper"])
        info = dict(info or {})
        info.setdefault("wall_s", time.perf_counter() - self.started)
        return Episode(
            task=self.task,
            seed=self.seed,
            times=np.arange(n_steps) / envs.CONTROL_FREQ,
            eef_pos=rows["eef_pos"],
            eef_quat=rows["eef_quat"],
            gripper=rows["gripper"],
            gripper_qpos=rows["gripper_qpos"],
            joint_pos=rows["joint_pos"],
            actions=rows["actions"],
            object_poses={k: np.array(v) for k, v in self.poses.items()},
            success=bool(self.env._check_success()),
            rewards=rows["rewards"],
            states=rows["states"],
            observations={k: np.array(v) for k, v in self.obs_rows.items()},
            phases=rows["phases"].astype(str),
            info=info,
            model_xml=self.env.sim.model.get_xml(),
            frames=np.stack(self.frames) if self.frames else None,
        )

    def _append(self, name: str, value: Any) -> None:
        self.rows.setdefault(name, []).append(value)

    def _continuous(self, name: str, quat: np.ndarray) -> np.ndarray:
        quat = envs.same_hemisphere(quat, self._last_quats.get(name))
        self._last_quats[name] = quat
        return quat
