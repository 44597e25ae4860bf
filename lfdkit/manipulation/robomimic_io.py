"""Episodes to and from HDF5 files in robomimic's (and robosuite's) dataset layout.

The layout (robomimic's "Dataset Structure"; names under ``obs/`` are robosuite's own)::

    data                          group; attrs: total (samples in all demos), env_args (JSON:
                                  env_name, type = 1 (robosuite), env_version, env_kwargs with
                                  robots and controller_configs), and lfdkit_* (below)
    data/demo_<i>                 group per demonstration, i = 0, 1, ...; attrs: num_samples,
                                  model_file (MJCF, when known), seed, success, lfdkit_info
        actions                   (T, 7) absolute grip-site position m, rotation vector rad,
                                  gripper in [-1, 1]
        rewards                   (T,) robosuite's sparse reward after each action
        dones                     (T,) 1 at the last step, else 0
        states                    (T, n) MuJoCo's flattened state before each action (if known)
        obs/robot0_eef_pos        (T, 3) grip site, m
        obs/robot0_eef_quat       (T, 4) xyzw of robosuite's ``robot0_right_hand`` body (what
                                  robosuite 1.5 observes under this name)
        obs/robot0_eef_quat_site  (T, 4) xyzw of the grip site (the frame of eef_pos and of the
                                  actions; :attr:`Episode.eef_quat`)
        obs/robot0_gripper_qpos   (T, 6) rad
        obs/robot0_joint_pos      (T, 6) rad
        obs/<object keys>         the task's robosuite object observations: cube_pos,
                                  cube_quat (Lift); cubeA_pos, cubeA_quat, cubeB_pos,
                                  cubeB_quat (Stack); door_pos, handle_pos, hinge_qpos,
                                  handle_qpos (Door); and every other low-dimensional
                                  observation the episode recorded (``object`` included)
        lfdkit/gripper            (T,) the commanded gripper, 0 open .. 1 closed
        lfdkit/object_poses/<n>   (T, 7) each object's pose, position + xyzw
        lfdkit/phases             (T,) the demonstrator's phase names

``data.attrs`` also holds ``lfdkit_task``, ``lfdkit_control_freq``, ``lfdkit_n_attempted``,
``lfdkit_n_succeeded`` and ``lfdkit_success_rate`` (of the demonstrations given to the writer,
failed ones included) and ``lfdkit_include_failed``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.manipulation import env as envs
from lfdkit.manipulation.episode import Episode

#: robomimic's ``EnvType.ROBOSUITE_TYPE``.
ROBOSUITE_ENV_TYPE = 1
#: Rotation from the grip site's frame to robosuite's ``robot0_right_hand`` body (xyzw): a
#: quarter turn about the site's z axis, fixed by the UR5e + Robotiq 2F-85 model.
SITE_TO_HAND = np.array([0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)])
#: robosuite's observation names of each task's object state, taken from the object poses
#: when an episode carries no raw observations: name -> (pose name, position or quaternion).
OBJECT_KEYS: dict[str, dict[str, tuple[str, slice]]] = {
    "Lift": {"cube_pos": ("cube", slice(0, 3)), "cube_quat": ("cube", slice(3, 7))},
    "Stack": {
        "cubeA_pos": ("cubeA", slice(0, 3)),
        "cubeA_quat": ("cubeA", slice(3, 7)),
        "cubeB_pos": ("cubeB", slice(0, 3)),
        "cubeB_quat": ("cubeB", slice(3, 7)),
    },
    "Door": {"door_pos": ("door", slice(0, 3)), "handle_pos": ("handle", slice(0, 3))},
}


def env_args(task: str) -> dict[str, Any]:
    """robomimic's ``env_args`` for ``task`` as built by :func:`~lfdkit.manipulation.env.make_env`."""
    robosuite = envs._import_robosuite()
    return {
        "env_name": envs.check_task(task),
        "type": ROBOSUITE_ENV_TYPE,
        "env_version": robosuite.__version__,
        "env_kwargs": envs.env_kwargs(task),
    }


def write_hdf5(
    path: str | Path,
    episodes: Sequence[Episode],
    task: str,
    include_failed: bool = False,
    env_arguments: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Write ``episodes`` of ``task`` to ``path`` (replacing it) in robomimic's layout.

    Failed episodes are left out unless ``include_failed``; the success rate over all of
    ``episodes`` is kept in ``data.attrs`` either way. ``env_arguments`` replaces
    :func:`env_args` (which builds robosuite's controller config). Returns a summary: the
    numbers of episodes attempted, succeeded and written, and the success rate.
    """
    import h5py

    envs.check_task(task)
    wrong = sorted({episode.task for episode in episodes} - {task})
    if wrong:
        raise ValueError(f"write_hdf5: episodes of {wrong} given for a {task} file")
    kept = [episode for episode in episodes if include_failed or episode.success]
    n_succeeded = sum(episode.success for episode in episodes)
    summary = {
        "n_attempted": len(episodes),
        "n_succeeded": n_succeeded,
        "n_written": len(kept),
        "success_rate": n_succeeded / len(episodes) if episodes else float("nan"),
    }
    arguments = env_args(task) if env_arguments is None else env_arguments
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as file:
        data = file.create_group("data")
        data.attrs["total"] = int(sum(episode.n_steps for episode in kept))
        data.attrs["env_args"] = json.dumps(arguments)
        data.attrs["lfdkit_task"] = task
        data.attrs["lfdkit_control_freq"] = envs.CONTROL_FREQ
        data.attrs["lfdkit_include_failed"] = include_failed
        for key, value in summary.items():
            data.attrs[f"lfdkit_{key}"] = value
        for index, episode in enumerate(kept):
            _write_demo(data.create_group(f"demo_{index}"), episode)
    return summary


def _write_demo(group: Any, episode: Episode) -> None:
    group.attrs["num_samples"] = episode.n_steps
    if episode.model_xml is not None:
        group.attrs["model_file"] = episode.model_xml
    group.attrs["seed"] = episode.seed
    group.attrs["success"] = bool(episode.success)
    group.attrs["lfdkit_info"] = json.dumps(episode.info, default=_json_default)
    group.create_dataset("actions", data=episode.actions)
    group.create_dataset("rewards", data=episode.rewards)
    dones = np.zeros(episode.n_steps, dtype=np.int64)
    dones[-1:] = 1
    group.create_dataset("dones", data=dones)
    if episode.states is not None:
        group.create_dataset("states", data=episode.states)
    for key, value in observations(episode).items():
        group.create_dataset(f"obs/{key}", data=value)
    group.create_dataset("lfdkit/gripper", data=episode.gripper)
    for name, pose in episode.object_poses.items():
        group.create_dataset(f"lfdkit/object_poses/{name}", data=pose)
    if episode.phases is not None:
        group.create_dataset("lfdkit/phases", data=np.asarray(episode.phases, dtype="S"))


def observations(episode: Episode) -> dict[str, np.ndarray]:
    """The ``obs/`` datasets of ``episode``: its recorded robosuite observations, with the
    robot's keys taken from the episode's own arrays and, where nothing was recorded, the
    hand quaternion and the task's object keys derived from the poses."""
    from scipy.spatial.transform import Rotation

    obs = dict(episode.observations)
    obs["robot0_eef_pos"] = episode.eef_pos
    obs["robot0_eef_quat_site"] = episode.eef_quat
    obs["robot0_gripper_qpos"] = episode.gripper_qpos
    obs["robot0_joint_pos"] = episode.joint_pos
    if "robot0_eef_quat" not in obs:
        hand = Rotation.from_quat(episode.eef_quat) * Rotation.from_quat(SITE_TO_HAND)
        obs["robot0_eef_quat"] = envs.continuous_quats(hand.as_quat())
    for key, (name, part) in OBJECT_KEYS[episode.task].items():
        if key not in obs and name in episode.object_poses:
            obs[key] = episode.object_poses[name][:, part]
    return obs


def read_hdf5(path: str | Path) -> list[Episode]:
    """The episodes in a file written by :func:`write_hdf5` (times from its control rate)."""
    import h5py

    episodes = []
    with h5py.File(path, "r") as file:
        data = file["data"]
        task = str(data.attrs["lfdkit_task"])
        control_freq = float(data.attrs.get("lfdkit_control_freq", envs.CONTROL_FREQ))
        names = sorted(data.keys(), key=lambda name: int(name.split("_")[-1]))
        for name in names:
            episodes.append(_read_demo(data[name], task, control_freq))
    return episodes


def _read_demo(group: Any, task: str, control_freq: float) -> Episode:
    obs = {key: np.array(value) for key, value in group["obs"].items()}
    n_steps = int(group.attrs["num_samples"])
    extra = group.get("lfdkit")
    poses = {}
    gripper = (np.array(group["actions"][:, 6]) + 1.0) / 2.0
    phases = None
    if extra is not None:
        gripper = np.array(extra["gripper"])
        poses = {key: np.array(value) for key, value in extra["object_poses"].items()}
        if "phases" in extra:
            phases = np.array(extra["phases"]).astype(str)
    model = group.attrs.get("model_file")
    return Episode(
        task=task,
        seed=int(group.attrs["seed"]),
        times=np.arange(n_steps) / control_freq,
        eef_pos=obs["robot0_eef_pos"],
        eef_quat=obs.get("robot0_eef_quat_site", obs["robot0_eef_quat"]),
        gripper=gripper,
        gripper_qpos=obs["robot0_gripper_qpos"],
        joint_pos=obs["robot0_joint_pos"],
        actions=np.array(group["actions"]),
        object_poses=poses,
        success=bool(group.attrs["success"]),
        rewards=np.array(group["rewards"]),
        states=np.array(group["states"]) if "states" in group else None,
        observations=obs,
        phases=phases,
        info=json.loads(group.attrs.get("lfdkit_info", "{}")),
        model_xml=None if model is None else str(model),
    )


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON-able: {type(value).__name__}")
