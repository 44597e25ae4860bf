"""robosuite's Lift, Stack and Door tasks with the UR5e under an absolute world-frame OSC.

Every environment here runs robosuite's UR5e composite controller ``BASIC`` with the right arm
set to ``OSC_POSE``, ``input_type="absolute"``, ``input_ref_frame="world"`` at 20 Hz and no
initialisation noise: an action is ``(x, y, z, rx, ry, rz, grip)``, the world position (m) and
rotation vector (rad) of the grip site ``gripper0_right_grip_site`` and the gripper command in
``[-1, 1]`` (-1 open, +1 closed; robosuite's Robotiq 2F-85 only uses its sign).

Quaternions are ``xyzw`` throughout, as in robosuite's observations. The end-effector pose read
here is the grip site's (the frame the OSC servoes; robosuite 1.5 calls its quaternion
``robot0_eef_quat_site``, while its ``robot0_eef_quat`` is the hand body's).

A seed fixes the object placement: :func:`reset_to_seed` reseeds the environment's generator,
which robosuite's placement sampler draws from, before resetting, so the same seed gives the
same scene in a new environment or a reused one.

robosuite and mujoco are imported inside the functions that build or read an environment, so
importing this module is cheap.
"""

from __future__ import annotations

import logging
import os
from typing import Any

import numpy as np

TASKS = ("Lift", "Stack", "Door")
CONTROL_FREQ = 20
ROBOT = "UR5e"
GRIP_SITE = "gripper0_right_grip_site"
#: Longest episode an environment accepts (steps); demonstrators stop well before it.
HORIZON = 2000
#: robosuite's own names of each task's object positions and orientations in the observation
#: (the door's orientation is not observed: it is read from the simulator).
OBJECT_OBSERVATIONS: dict[str, dict[str, tuple[str, str | None]]] = {
    "Lift": {"cube": ("cube_pos", "cube_quat")},
    "Stack": {"cubeA": ("cubeA_pos", "cubeA_quat"), "cubeB": ("cubeB_pos", "cubeB_quat")},
    "Door": {"door": ("door_pos", None), "handle": ("handle_pos", None)},
}
#: Pads of the Robotiq 2F-85 (their contacts decide a grasp).
LEFT_PAD = "gripper0_right_left_fingerpad_collision"
RIGHT_PAD = "gripper0_right_right_fingerpad_collision"


def check_task(task: str) -> str:
    """``task`` if it is one of :data:`TASKS`, else a ValueError that lists them."""
    if task not in TASKS:
        raise ValueError(f"manipulation: unknown task {task!r}; available: {list(TASKS)}")
    return task


def controller_config() -> dict[str, Any]:
    """robosuite's UR5e ``BASIC`` composite controller with an absolute world-frame OSC arm."""
    robosuite = _import_robosuite()
    config = robosuite.load_composite_controller_config(robot=ROBOT)
    config["body_parts"]["right"].update(
        type="OSC_POSE", input_type="absolute", input_ref_frame="world"
    )
    return config


def env_kwargs(task: str) -> dict[str, Any]:
    """The keyword arguments of ``robosuite.make(task, **kwargs)`` used here (JSON-able), as
    robomimic stores them in a dataset's ``env_args``."""
    check_task(task)
    return {
        "robots": [ROBOT],
        "controller_configs": controller_config(),
        "has_renderer": False,
        "has_offscreen_renderer": False,
        "use_camera_obs": False,
        "use_object_obs": True,
        "reward_shaping": False,
        "initialization_noise": None,
        "control_freq": CONTROL_FREQ,
        "horizon": HORIZON,
        "ignore_done": True,
        "hard_reset": False,
    }


def make_env(
    task: str,
    seed: int,
    render: bool = False,
    camera: str = "frontview",
    width: int = 256,
    height: int = 256,
) -> Any:
    """A robosuite environment of ``task`` reset at ``seed`` (see :func:`reset_to_seed`).

    Headless; with ``render=True`` it also gets an offscreen renderer for :func:`render_frame`
    (``camera`` at ``width`` x ``height`` pixels; camera observations stay off).
    """
    robosuite = _import_robosuite()
    kwargs = env_kwargs(task)
    if render:
        kwargs.update(has_offscreen_renderer=True, camera_names=camera)
        kwargs.update(camera_widths=width, camera_heights=height)
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = robosuite.make(task, seed=seed, **kwargs)
    env.render_settings = (camera, width, height)
    reset_to_seed(env, seed)
    return env


def reset_to_seed(env: Any, seed: int) -> dict[str, np.ndarray]:
    """Reset ``env`` with its object placement drawn from ``seed``; returns the observation.

    The environment's generator and its placement sampler's are replaced by a fresh
    ``default_rng(seed)``, so the placement depends on the seed alone.
    """
    rng = np.random.default_rng(seed)
    env.rng = rng
    env.seed = seed
    if getattr(env, "placement_initializer", None) is not None:
        env.placement_initializer.rng = rng
    observation = env.reset()
    env.sim.forward()
    return observation


def render_frame(env: Any) -> np.ndarray:
    """An upright ``(height, width, 3)`` uint8 frame from the camera :func:`make_env` was given
    (MuJoCo's offscreen frames come bottom row first; this flips them)."""
    if not env.has_offscreen_renderer:
        raise ValueError("manipulation: render_frame needs make_env(..., render=True)")
    camera, width, height = env.render_settings
    frame = env.sim.render(camera_name=camera, width=width, height=height)
    return np.ascontiguousarray(frame[::-1])


def eef_pose(env: Any) -> tuple[np.ndarray, np.ndarray]:
    """World position ``(3,)`` m and ``xyzw`` quaternion ``(4,)`` of the grip site now."""
    site = env.sim.model.site_name2id(GRIP_SITE)
    rotation = env.sim.data.site_xmat[site].reshape(3, 3)
    return np.array(env.sim.data.site_xpos[site]), quat_from_matrix(rotation)


def joint_positions(env: Any) -> np.ndarray:
    """The UR5e's 6 joint angles ``(6,)`` rad now."""
    return np.array(env.sim.data.qpos[env.robots[0]._ref_joint_pos_indexes])


def gripper_qpos(env: Any) -> np.ndarray:
    """The gripper's joint positions now, as robosuite observes them (``(6,)`` rad for the
    Robotiq 2F-85: both fingers' outer knuckle, inner finger and inner knuckle)."""
    robot = env.robots[0]
    return np.array(env.sim.data.qpos[robot._ref_gripper_joint_pos_indexes["right"]])


def gripper_opening(env: Any) -> float:
    """Distance (m) between the two finger pads' inner faces now: about 0.085 m open, and no
    less than about 0.06 m closed on nothing (the 2F-85's linkage stops there in robosuite)."""
    model, data = env.sim.model, env.sim.data
    left, right = (model.geom_name2id(name) for name in (LEFT_PAD, RIGHT_PAD))
    site = model.site_name2id(GRIP_SITE)
    closing_axis = data.site_xmat[site].reshape(3, 3)[:, 0]
    centres = float(closing_axis @ (data.geom_xpos[left] - data.geom_xpos[right]))
    return centres - model.geom_size[left][1] - model.geom_size[right][1]


def pads_touching(env: Any, geoms: Any) -> tuple[bool, bool]:
    """Whether the left and the right finger pad each touch one of ``geoms`` (a robosuite
    object or geom names) now."""
    gripper = env.robots[0].gripper["right"]
    pads = gripper.important_geoms
    return (
        env.check_contact(pads["left_fingerpad"], geoms),
        env.check_contact(pads["right_fingerpad"], geoms),
    )


def object_poses(env: Any) -> dict[str, np.ndarray]:
    """Each task object's world pose ``(7,)``: position m and ``xyzw`` quaternion, now.

    Lift: ``cube``; Stack: ``cubeA``, ``cubeB``; Door: ``door`` (the door panel's body, as
    robosuite's ``door_pos``) and ``handle`` (robosuite's ``handle_pos``, with the lever's
    orientation).
    """
    data = env.sim.data
    task = type(env).__name__
    if task == "Door":
        door = env.object_body_ids["door"]
        latch = env.object_body_ids["latch"]
        handle = np.array(env._handle_xpos)
        return {
            "door": _pose(data.body_xpos[door], data.body_xquat[door]),
            "handle": _pose(handle, data.body_xquat[latch]),
        }
    if task == "Lift":
        bodies = {"cube": env.cube_body_id}
    else:
        bodies = {"cubeA": env.cubeA_body_id, "cubeB": env.cubeB_body_id}
    return {name: _pose(data.body_xpos[b], data.body_xquat[b]) for name, b in bodies.items()}


def low_dim_observations(observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """robosuite's per-key low-dimensional observations under robomimic's names: images and
    the concatenated ``robot0_proprio-state`` left out, ``object-state`` named ``object``."""
    kept = {}
    for key, value in observation.items():
        if key.endswith("_image") or key.endswith("_depth") or key.endswith("proprio-state"):
            continue
        kept["object" if key == "object-state" else key] = np.atleast_1d(np.asarray(value))
    return kept


def quat_from_matrix(rotation: np.ndarray) -> np.ndarray:
    """``xyzw`` unit quaternion ``(4,)`` of a rotation matrix ``(3, 3)`` (either sign: see
    :func:`same_hemisphere`)."""
    from scipy.spatial.transform import Rotation

    return np.asarray(Rotation.from_matrix(rotation).as_quat())


def same_hemisphere(quat: np.ndarray, reference: np.ndarray | None) -> np.ndarray:
    """``quat`` or ``-quat`` (the same rotation), whichever is nearer ``reference``: a sequence
    made so has no sign flips. The gripper pointing down is a half turn, where ``w`` is near 0
    and a fixed sign convention would flip back and forth."""
    quat = np.asarray(quat, dtype=float)
    if reference is not None and quat @ reference < 0:
        return -quat
    return quat


def continuous_quats(quats: np.ndarray) -> np.ndarray:
    """``(T, 4)`` quaternions with each one's sign chosen nearest the one before (the same
    rotations, no sign flips along the sequence)."""
    out = np.array(quats, dtype=float)
    for k in range(1, len(out)):
        out[k] = same_hemisphere(out[k], out[k - 1])
    return out


def _pose(position: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    quat = np.asarray(quat_wxyz, dtype=float)[[1, 2, 3, 0]]
    return np.concatenate([np.asarray(position, dtype=float), quat / np.linalg.norm(quat)])


def _only_errors(record: logging.LogRecord) -> bool:
    return record.levelno >= logging.ERROR


def _import_robosuite() -> Any:
    """robosuite, imported quietly: its import warns about a missing private macro file and
    optional packages the UR5e does not use; later warnings are kept."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    logger = logging.getLogger("robosuite_logs")
    logger.addFilter(_only_errors)
    try:
        import robosuite
    finally:
        logger.removeFilter(_only_errors)
    logger.setLevel(logging.WARNING)
    return robosuite
