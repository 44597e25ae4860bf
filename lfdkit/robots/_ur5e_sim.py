"""The robosuite/MuJoCo side of the ``ur5e`` robot, imported when the robot first executes.

The scene is robosuite's Lift table without the cube: a UR5e at the edge of an 0.8 m table whose
top is at z = 0.8 m. Instead of a gripper the flange carries a rigid pen of
:data:`~lfdkit.robots._drawing.PEN_LENGTH`: the controlled site is moved to the pen tip, so the
controller servoes the tip itself. (The default Robotiq gripper's passive finger joints shake
the arm by a few millimetres and halve the simulation speed.) The arm runs
robosuite's UR5e composite controller with its arm part set to ``OSC_POSE`` with
``input_type="absolute"`` and ``input_ref_frame="world"``: every control step sends the pen's
world position and a fixed orientation (the pen perpendicular to the drawing plane).

Rendering is headless: ``MUJOCO_GL`` defaults to ``egl`` (on a machine without a GPU, Mesa's
llvmpipe), and frames come from :class:`mujoco.Renderer`, not robosuite's offscreen renderer,
so the environment is built with ``has_offscreen_renderer=False``: with ``camera_frames=0`` no
GL context is ever created.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Container, Iterable, Sequence, Sized

import numpy as np
from scipy.spatial.transform import Rotation

from lfdkit.budget import progress
from lfdkit.errors import ConfigError
from lfdkit.robots._drawing import PEN_LENGTH, SIMULATION_HZ
from lfdkit.timing import time_path

os.environ.setdefault("MUJOCO_GL", "egl")

_ROBOSUITE_LOGGER = logging.getLogger("robosuite_logs")


def _only_errors(record: logging.LogRecord) -> bool:
    return record.levelno >= logging.ERROR


# PyOpenGL (imported by mujoco for EGL) reports at INFO that an optional speed-up is missing.
logging.getLogger("OpenGL").setLevel(logging.WARNING)
# robosuite warns at import about a missing private macro file and optional packages
# (robosuite_models, mink) that the UR5e does not use; later warnings are kept.
_ROBOSUITE_LOGGER.addFilter(_only_errors)
try:
    import mujoco
    import robosuite
    from robosuite.environments.manipulation.manipulation_env import ManipulationEnv
    from robosuite.models.arenas import TableArena
    from robosuite.models.tasks import ManipulationTask
finally:
    _ROBOSUITE_LOGGER.removeFilter(_only_errors)
_ROBOSUITE_LOGGER.setLevel(logging.WARNING)


class DrawingTable(ManipulationEnv):
    """One robot at the edge of an empty table (robosuite's Lift scene without the cube)."""

    def __init__(
        self,
        robots: str,
        table_full_size: tuple[float, float, float] = (0.8, 0.8, 0.05),
        table_offset: tuple[float, float, float] = (0.0, 0.0, 0.8),
        **kwargs,
    ) -> None:
        self.table_full_size = table_full_size
        self.table_offset = np.array(table_offset)
        super().__init__(robots=robots, **kwargs)

    def reward(self, action: np.ndarray | None = None) -> float:
        return 0.0

    def _check_success(self) -> bool:
        return False

    def _load_model(self) -> None:
        super()._load_model()
        robot_model = self.robots[0].robot_model
        robot_model.set_base_xpos(robot_model.base_xpos_offset["table"](self.table_full_size[0]))
        arena = TableArena(table_full_size=self.table_full_size, table_offset=self.table_offset)
        arena.set_origin([0, 0, 0])
        self.model = ManipulationTask(
            mujoco_arena=arena, mujoco_robots=[robot.robot_model for robot in self.robots]
        )


def pen_rotvec(home_rotation: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """World rotation vector of the pen pose: the home pose turned so the pen points into the
    plane (its z axis along ``-normal``) with the least rotation."""
    align, _ = Rotation.align_vectors([-np.asarray(normal)], [home_rotation[:, 2]])
    return (align * Rotation.from_matrix(home_rotation)).as_rotvec()


class Camera:
    """Offscreen frames from a free camera looking at ``lookat``, with the pen's ink drawn in."""

    def __init__(
        self,
        model: mujoco.MjModel,
        size: Sequence[int],
        lookat: np.ndarray,
        view: Sequence[float],
    ) -> None:
        width, height = int(size[0]), int(size[1])
        try:
            self.renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as err:
            raise ConfigError(
                f"robot 'ur5e': camera frames need offscreen OpenGL, which failed with "
                f"MUJOCO_GL={os.environ.get('MUJOCO_GL')} ({type(err).__name__}: {err}). "
                "Install libegl1 (Debian/Ubuntu) or set MUJOCO_GL=osmesa with libosmesa6, "
                "or set robot.camera_frames=0 to draw without frames"
            ) from err
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = lookat
        self.camera.azimuth, self.camera.elevation, self.camera.distance = (float(v) for v in view)
        self.option = mujoco.MjvOption()
        self.option.geomgroup[0] = 0  # robosuite's collision geoms
        self.render_s = 0.0

    def frame(
        self, data: mujoco.MjData, pen: np.ndarray, ink: np.ndarray, goal: np.ndarray | None = None
    ) -> np.ndarray:
        """``(height, width, 3)`` uint8 image with the pen ``(2, 3)`` m (flange, tip), the
        ink ``(k, 3)`` m and, if given, the goal ``(3,)`` m (a red dot) drawn in."""
        started = time.perf_counter()
        self.renderer.update_scene(data, camera=self.camera, scene_option=self.option)
        if goal is not None:
            self._add_capsule(goal, goal + [0.0, 0.0, 0.002], 0.004, (0.8, 0.1, 0.1, 1.0))
        step = max(1, len(ink) // 400)
        self._add_capsule(pen[0], pen[1], 0.005, (0.15, 0.15, 0.15, 1.0))
        for start, end in zip(ink[:-step:step], ink[step::step], strict=True):
            self._add_capsule(start, end, 0.0015, (0.05, 0.1, 0.6, 1.0))
        image = self.renderer.render().copy()
        self.render_s += time.perf_counter() - started
        return image

    def _add_capsule(
        self, start: np.ndarray, end: np.ndarray, radius: float, rgba: Sequence[float]
    ) -> None:
        scene = self.renderer.scene
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom,
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            np.zeros(3),
            np.zeros(3),
            np.eye(3).ravel(),
            np.asarray(rgba, dtype=np.float32),
        )
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, start, end)
        scene.ngeom += 1

    def close(self) -> None:
        self.renderer.close()


class Ur5eSim:
    """A UR5e drawing cell in robosuite, built once and reused for every execution.

    Args:
        control_freq: control steps per second (divides 500 Hz).
        kp: OSC stiffness of position and orientation.
        damping_ratio: OSC damping ratio.
    """

    def __init__(self, control_freq: int, kp: float, damping_ratio: float) -> None:
        started = time.perf_counter()
        config = robosuite.load_composite_controller_config(robot="UR5e")
        config["body_parts"]["right"].update(
            type="OSC_POSE",
            input_type="absolute",
            input_ref_frame="world",
            kp=kp,
            damping_ratio=damping_ratio,
        )
        self.env = DrawingTable(
            robots="UR5e",
            controller_configs=config,
            has_renderer=False,
            has_offscreen_renderer=False,
            use_camera_obs=False,
            initialization_noise=None,
            control_freq=control_freq,
            horizon=2**31 - 1,
            ignore_done=True,
            hard_reset=False,
            gripper_types=None,
        )
        self.env.reset()
        self.create_s = time.perf_counter() - started
        self.model = self.env.sim.model._model
        self.data = self.env.sim.data._data
        controller = self.env.robots[0].part_controllers["right"]
        self.site = self.model.site(controller.ref_name).id
        self.flange = self.model.site_bodyid[self.site]
        # The site's z axis points out of the flange. The compiler marked the site as sharing
        # its body's frame, which would make MuJoCo ignore the new offset.
        self.model.site_pos[self.site] = (0.0, 0.0, PEN_LENGTH)
        self.model.site_sameframe[self.site] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
        self.substeps = SIMULATION_HZ // control_freq
        self.control_freq = control_freq
        self.home_position, self.home_rotation = self.pen_pose()
        self.shoulder = self.data.body("robot0_shoulder_link").xpos.copy()
        self.n_substeps = 0
        self._action = np.zeros(self.env.action_dim)
        arm = self.env.robots[0]
        #: The arm's joints (robosuite's names, ``robot0_`` dropped) and their qpos indices.
        self.joint_names = [name.removeprefix("robot0_") for name in arm.robot_joints]
        self._joint_index = np.asarray(arm._ref_joint_pos_indexes)
        #: The joint angles ``(k, 6)`` rad at each step of the last :meth:`follow`.
        self.last_joints = np.zeros((0, len(self.joint_names)))

    def flange_position(self) -> np.ndarray:
        """World position ``(3,)`` m of the flange, as of the last :meth:`pen_pose`."""
        return self.data.xpos[self.flange].copy()

    def pen_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The pen tip's world position ``(3,)`` m and rotation ``(3, 3)`` now."""
        mujoco.mj_kinematics(self.model, self.data)
        return (
            self.data.site_xpos[self.site].copy(),
            self.data.site_xmat[self.site].reshape(3, 3).copy(),
        )

    def command(self, position: np.ndarray, rotvec: np.ndarray) -> None:
        """One control step towards the absolute world pose ``(position, rotvec)``."""
        self._action[:3], self._action[3:6] = position, rotvec
        self.env.step(self._action)
        self.n_substeps += self.substeps

    def move_to(
        self,
        target: np.ndarray,
        rotvec: np.ndarray,
        max_speed: float,
        max_acceleration: float,
        settle_s: float,
    ) -> None:
        """A straight move from where the pen is to ``target``, then ``settle_s`` of holding."""
        here = self.pen_pose()[0]
        if np.linalg.norm(target - here) > 1e-6:
            line = np.stack([here, target])
            _, waypoints = time_path(
                line, np.array([0.0, 1.0]), self.control_freq, max_speed, max_acceleration
            )
            for waypoint in waypoints[1:]:
                self.command(waypoint, rotvec)
        for _ in range(int(round(settle_s * self.control_freq))):
            self.command(target, rotvec)

    def follow(
        self,
        setpoints: Iterable[tuple[np.ndarray, np.ndarray | None]],
        rotvec: np.ndarray,
        camera: Camera | None,
        frame_steps: Container[int],
    ) -> tuple[np.ndarray, np.ndarray | None, float]:
        """Send each set-point ``(3,)`` m as it comes, one per control step, reading the pen
        tip before each; a set-point comes with the goal ``(3,)`` m to mark in the frames, or
        None.

        Returns ``(executed (m, 3) m, frames at the steps in frame_steps (k, h, w, 3) or None,
        the largest angle between the pen axis and its commanded axis in degrees)``.
        """
        axis = Rotation.from_rotvec(rotvec).as_matrix()[:, 2]
        executed = []
        frames = []
        tilt = 0.0
        total = len(setpoints) if isinstance(setpoints, Sized) else None
        joints = []
        for k, (setpoint, goal) in enumerate(progress(setpoints, total, "ur5e", "step")):
            position, rotation = self.pen_pose()
            executed.append(position)
            joints.append(self.data.qpos[self._joint_index].copy())
            tilt = max(tilt, _angle_deg(rotation[:, 2], axis))
            if camera is not None and k in frame_steps:
                pen = np.stack([self.flange_position(), position])
                frames.append(camera.frame(self.data, pen, np.array(executed), goal))
            self.command(setpoint, rotvec)
        self.last_joints = np.array(joints).reshape(-1, len(self.joint_names))
        return np.array(executed), (np.stack(frames) if frames else None), tilt


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))
