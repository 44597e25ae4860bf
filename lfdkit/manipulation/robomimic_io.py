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
failed ones included), ``lfdkit_include_failed`` and, from ``lfdkit record``,
``lfdkit_recording`` (its settings, JSON).

:func:`read_hdf5` gives the :class:`~lfdkit.manipulation.episode.Episode` back (every array
above); :func:`read_demonstrations` gives each demonstration's grip-site path as an lfdkit
:class:`~lfdkit.types.Demonstration` (what the ``files`` dataset reads from a ``.hdf5`` file),
which asks only for robomimic's own keys. Both raise one :class:`~lfdkit.errors.DataError`
naming the file for a file they cannot use.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.errors import DataError, one_line
from lfdkit.manipulation import env as envs
from lfdkit.manipulation.episode import Episode
from lfdkit.reading import NotRegularFile, open_regular
from lfdkit.types import Demonstration

#: A demonstration's group name under ``data``.
DEMO_NAME = re.compile(r"demo_[0-9]+")
#: What :func:`read_hdf5` needs in each demonstration group.
REQUIRED_KEYS = (
    "actions",
    "rewards",
    "obs/robot0_eef_pos",
    "obs/robot0_eef_quat",
    "obs/robot0_gripper_qpos",
    "obs/robot0_joint_pos",
)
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
    attributes: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Write ``episodes`` of ``task`` to ``path`` (replacing it) in robomimic's layout.

    Failed episodes are left out unless ``include_failed``; the success rate over all of
    ``episodes`` is kept in ``data.attrs`` either way. ``env_arguments`` replaces
    :func:`env_args` (which builds robosuite's controller config); ``attributes`` (JSON-able) are
    kept as JSON in ``data.attrs["lfdkit_<key>"]`` (the recording's settings). Returns a summary: the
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
        for key, value in (attributes or {}).items():
            data.attrs[f"lfdkit_{key}"] = json.dumps(value, default=_json_default)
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
    """The episodes in a file written by :func:`write_hdf5` (times from its control rate).

    A file that is not such a dataset (not HDF5, no ``data/demo_<i>`` groups, a missing or
    misshapen array, a task other than Lift, Stack or Door) raises one
    :class:`~lfdkit.errors.DataError` naming the file and the demonstration.
    """
    path = Path(path)
    with _opened(path) as file:
        data, names = _demos(file, path)
        task = _task(data, path)
        if task not in envs.TASKS:
            raise DataError(
                f"{path} holds {task} demonstrations; an Episode is one of {list(envs.TASKS)} "
                "(read_demonstrations reads the end-effector positions of any robomimic file)"
            )
        control_freq = _control_freq(data, path)
        episodes = []
        for name in names:
            group = data[name]
            try:
                episodes.append(_read_demo(group, task, control_freq))
            except (KeyError, IndexError, ValueError, TypeError) as err:
                raise DataError(f"{path}: data/{name} {_reason(err)}") from err
    return episodes


def read_demonstrations(
    path: str | Path, units: str = "m", label: str | None = None
) -> list[Demonstration]:
    """The grip-site paths of a robomimic-layout HDF5 file as lfdkit demonstrations.

    One :class:`~lfdkit.types.Demonstration` per ``data/demo_<i>`` (in index order):
    ``positions`` are ``obs/robot0_eef_pos`` ``(T, 3)`` (m, world frame), ``times`` are the
    control steps (``1 / control_freq`` apart, from ``data.attrs`` or ``env_args``, else
    20 Hz), ``label`` is ``label`` or else the file's task (``Lift``), ``source`` is
    ``<path>:data/demo_<i>``. The channels, where the file has them (:func:`_channels`):
    ``orientations`` the grip site's xyzw quaternions (``obs/robot0_eef_quat_site``, the frame
    of ``eef_pos``; else robomimic's ``obs/robot0_eef_quat``), ``gripper`` 0 open .. 1 closed
    (``lfdkit/gripper``; else the actions' last column mapped from ``[-1, 1]``), ``joints``
    (``obs/robot0_joint_pos``, rad). Only robomimic's own keys are needed, so other robomimic
    low-dimensional datasets should read too. Problems raise one
    :class:`~lfdkit.errors.DataError` naming the file.
    """
    path = Path(path)
    with _opened(path) as file:
        data, names = _demos(file, path)
        task = _task(data, path)
        control_freq = _control_freq(data, path)
        demos = []
        for name in names:
            group = data[name]
            positions = _dataset(group, "obs/robot0_eef_pos", path, name)
            if positions.ndim != 2 or positions.shape[1] != 3 or len(positions) < 2:
                raise DataError(
                    f"{path}: data/{name}/obs/robot0_eef_pos has shape {positions.shape}; "
                    "expected (T, 3) with T >= 2"
                )
            _check_num_samples(group, len(positions), path, name)
            times = np.arange(len(positions)) / control_freq
            source = f"{path}:data/{name}"
            demos.append(
                Demonstration(
                    positions, times, label or task, units, source, **_channels(group, path, name)
                )
            )
    return demos


def _channels(group: Any, path: Path, name: str) -> dict[str, Any]:
    """The orientations, gripper and joints of one demonstration group, those it has
    (:func:`read_demonstrations`)."""
    channels = {}
    for key in ("obs/robot0_eef_quat_site", "obs/robot0_eef_quat"):
        if key in group:
            channels["orientations"] = _dataset(group, key, path, name)
            break
    if "lfdkit/gripper" in group:
        channels["gripper"] = _dataset(group, "lfdkit/gripper", path, name)
    elif "actions" in group:
        actions = _dataset(group, "actions", path, name)
        if actions.ndim == 2 and actions.shape[1] == 7:
            channels["gripper"] = np.clip((actions[:, -1] + 1.0) / 2.0, 0.0, 1.0)
    if "obs/robot0_joint_pos" in group:
        channels["joints"] = _dataset(group, "obs/robot0_joint_pos", path, name)
    return channels


@contextmanager
def _opened(path: Path) -> Iterator[Any]:
    """``path`` opened by h5py, never waiting on a FIFO; a file that is missing, not regular
    or not HDF5 (or that fails while it is read) raises one DataError naming it."""
    try:
        import h5py
    except ImportError as err:  # pragma: no cover - h5py comes with lfdkit[sim]
        raise DataError(f"reading {path} needs h5py: pip install 'lfdkit[sim]'") from err
    try:
        handle = open_regular(path)
    except NotRegularFile as err:
        raise DataError(f"{path} is {err.strerror}; give the .hdf5 file itself") from err
    except OSError as err:
        raise DataError(
            f"{path} cannot be opened ({err.strerror or err}); check that it exists and is readable"
        ) from err
    with handle:
        try:
            file = h5py.File(handle, "r")
        except (OSError, ValueError) as err:
            raise DataError(
                f"{path} is not an HDF5 file ({one_line(err)}): it is truncated, corrupt or of "
                "another format; re-record it (lfdkit record --task ...)"
            ) from err
        with file:
            try:
                yield file
            except (OSError, RuntimeError) as err:  # h5py reading a damaged dataset
                raise DataError(f"{path} cannot be read ({one_line(err)}); re-record it") from err


def _demos(file: Any, path: Path) -> tuple[Any, list[str]]:
    """The ``data`` group and its ``demo_<i>`` names in index order."""
    import h5py

    data = file.get("data")
    if not isinstance(data, h5py.Group):
        raise DataError(
            f"{path} has no 'data' group: it is not a robomimic dataset "
            "(data/demo_<i>/obs/robot0_eef_pos, ...)"
        )
    names = list(data.keys())
    odd = [name for name in names if not DEMO_NAME.fullmatch(name)]
    if odd:
        raise DataError(
            f"{path} holds {odd[:3]} under data/; a robomimic dataset holds only demo_0, "
            "demo_1, ..."
        )
    if not names:
        raise DataError(f"{path} holds no demonstrations (no data/demo_<i> group)")
    not_groups = [name for name in names if not isinstance(data[name], h5py.Group)]
    if not_groups:
        raise DataError(f"{path}: data/{not_groups[0]} is not a group of arrays")
    return data, sorted(names, key=lambda name: int(name.split("_")[-1]))


def _task(data: Any, path: Path) -> str:
    """The task: lfdkit's ``lfdkit_task``, else robomimic's ``env_args["env_name"]``."""
    if "lfdkit_task" in data.attrs:
        return _text(data.attrs["lfdkit_task"])
    env_name = _env_args(data, path).get("env_name")
    if not isinstance(env_name, str) or not env_name:
        raise DataError(
            f"{path} names no task: data.attrs has neither lfdkit_task nor env_args with env_name"
        )
    return env_name


def _env_args(data: Any, path: Path) -> dict[str, Any]:
    if "env_args" not in data.attrs:
        return {}
    try:
        value = json.loads(_text(data.attrs["env_args"]))
    except (ValueError, UnicodeDecodeError) as err:
        raise DataError(f"{path}: data.attrs['env_args'] is not JSON ({err})") from err
    if not isinstance(value, dict):
        raise DataError(f"{path}: data.attrs['env_args'] is not a JSON object")
    return value


def _control_freq(data: Any, path: Path) -> float:
    """Control steps per second: ``lfdkit_control_freq``, else ``env_args``'
    ``env_kwargs.control_freq``, else 20 (robosuite's default)."""
    if "lfdkit_control_freq" in data.attrs:
        value: Any = data.attrs["lfdkit_control_freq"]
    else:
        kwargs = _env_args(data, path).get("env_kwargs")
        kwargs = kwargs if isinstance(kwargs, dict) else {}
        value = kwargs.get("control_freq", envs.CONTROL_FREQ)
    try:
        rate = float(value)
    except (TypeError, ValueError):
        rate = float("nan")
    if not (np.isfinite(rate) and rate > 0):
        raise DataError(f"{path} has a control rate of {value!r}; expected a positive number")
    return rate


def _dataset(group: Any, key: str, path: Path, name: str) -> np.ndarray:
    """The numeric array ``group[key]``, or a DataError naming where it is missing."""
    import h5py

    item = group.get(key)
    if not isinstance(item, h5py.Dataset):
        what = "has no" if item is None else "has a group, not an array, at"
        raise DataError(f"{path}: data/{name} {what} {key}")
    value = np.array(item)
    if value.dtype.kind not in "fiu":
        raise DataError(f"{path}: data/{name}/{key} holds {value.dtype}, not numbers")
    return value


def _check_num_samples(group: Any, n_rows: int, path: Path, name: str) -> None:
    if "num_samples" in group.attrs and int(group.attrs["num_samples"]) != n_rows:
        raise DataError(
            f"{path}: data/{name} claims num_samples={int(group.attrs['num_samples'])} but its "
            f"arrays have {n_rows} rows"
        )


def _text(value: Any) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def _reason(err: Exception) -> str:
    """A KeyError's missing name or another error's message, as the end of a sentence."""
    if isinstance(err, KeyError):
        return f"lacks {err.args[0] if err.args else err}"
    return f"is not an lfdkit episode: {one_line(err)}"


def _read_demo(group: Any, task: str, control_freq: float) -> Episode:
    import h5py

    missing = [key for key in REQUIRED_KEYS if not isinstance(group.get(key), h5py.Dataset)]
    if missing:
        raise KeyError(", ".join(missing))
    obs = {key: np.array(value) for key, value in group["obs"].items()}
    n_steps = int(group.attrs.get("num_samples", len(obs["robot0_eef_pos"])))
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
        seed=int(group.attrs.get("seed", -1)),
        times=np.arange(n_steps) / control_freq,
        eef_pos=obs["robot0_eef_pos"],
        eef_quat=obs.get("robot0_eef_quat_site", obs["robot0_eef_quat"]),
        gripper=gripper,
        gripper_qpos=obs["robot0_gripper_qpos"],
        joint_pos=obs["robot0_joint_pos"],
        actions=np.array(group["actions"]),
        object_poses=poses,
        success=bool(group.attrs.get("success", False)),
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
