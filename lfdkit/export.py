"""``lfdkit export RUN_DIR``: a finished run's trajectory in files a real arm's software reads.

What is written (into ``out``, default ``RUN_DIR/export/``):

* ``format=csv`` (the default): ``cartesian.csv``, one row per sample: ``time_s``, the
  position (``x_m``, ``y_m``, ``z_m``: the axis and its unit) and its velocity (``vx_m_s``
  ...); for a robot run also the executed position (``executed_x_m`` ...). With joint
  angles in the run (``executed_joints``), ``joints.csv``: ``time_s``, each joint's angle
  (rad) and velocity (rad/s).
* ``format=json``: ``trajectory.json``, the same as one document laid out like ROS
  ``trajectory_msgs/JointTrajectory`` (``joint_names`` and ``points`` with
  ``time_from_start`` as ROS 2's ``{sec, nanosec}``, ``positions``, ``velocities``) beside a
  ``cartesian`` block.

A robot run exports what it commanded (the path timed within the robot's speed and
acceleration limits, world frame, metres) and what the simulated arm executed; a run without
a robot exports the planned trajectory (generalised, else generated) in the dataset's frame
and units, timed by the learner's own time stamps. Velocities are central differences
(``numpy.gradient``) over the time stamps.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.atomic import atomic_path, own_folder, remove_own
from lfdkit.errors import ConfigError, DataError, OutputError
from lfdkit.rundir import CONFIG_FILE, EXPORT_DIR, TRAJECTORIES_FILE, names_a_folder

#: The document format of ``trajectory.json``.
FORMAT = "lfdkit-trajectory/1"
FORMATS = ("csv", "json")
#: The keys ``lfdkit export`` takes after the run dir.
KEYS = ("format", "out")
AXES = ("x", "y", "z")
#: Every file an export writes (one of them may be missing: no joints, the other format).
EXPORTED = ("cartesian.csv", "joints.csv", "trajectory.json")


def _velocities(positions: np.ndarray, times: np.ndarray) -> np.ndarray:
    if len(times) < 2:
        return np.zeros_like(positions)
    return np.gradient(positions, times, axis=0)


def _check_path(
    run_dir: Path, times: np.ndarray, plan: np.ndarray, executed: np.ndarray | None
) -> None:
    """What goes to a real arm must be sound: time stamps strictly increasing, as many as the
    positions, every number finite; :class:`DataError` naming the file otherwise."""
    where = run_dir / TRAJECTORIES_FILE
    if plan.ndim != 2 or len(times) != len(plan) or len(plan) < 2:
        raise DataError(f"{where}: {len(times)} time stamps for {len(plan)} positions; re-run it")
    if executed is not None and executed.shape != plan.shape:
        raise DataError(
            f"{where}: the executed path {executed.shape} does not match the commanded one "
            f"{plan.shape}; re-run the run that wrote it"
        )
    arrays = [times, plan] + ([] if executed is None else [executed])
    if not all(np.isfinite(a).all() for a in arrays):
        raise DataError(
            f"{where} holds NaN or inf positions or times; re-run the run that wrote it"
        )
    if not np.all(np.diff(times) > 0):
        raise DataError(f"{where}: the time stamps do not strictly increase; re-run it")


def trajectory_of(run_dir: Path) -> dict[str, Any]:
    """What :func:`export` writes of ``run_dir``: ``source`` (``robot`` or ``planned``),
    ``frame``, ``units``, ``time_s``, ``commanded`` positions ``(n, d)`` (the plan), their
    ``velocities``, ``executed`` ``(n, d)`` or ``None``, and ``joints`` ``(n, k)`` rad with
    ``joint_names`` or ``None``; :class:`DataError` for a run dir that did not finish."""
    from lfdkit import report

    if not (run_dir / CONFIG_FILE).is_file():
        raise DataError(f"{run_dir} is not an lfdkit run directory (it has no {CONFIG_FILE})")
    metrics, saved = report.read(run_dir)
    needed = ("executed_times", "commanded") if "executed" in saved else ("generated_times",)
    lacking = [key for key in (*needed, "generated") if key not in saved]
    if lacking:
        raise DataError(
            f"{run_dir / TRAJECTORIES_FILE} has no {', '.join(lacking)}: it was written by an "
            "older lfdkit or damaged; re-run the run that wrote it"
        )
    if "executed" in saved and len(saved["executed"]):
        times = np.asarray(saved["executed_times"], dtype=float)
        plan = np.asarray(saved["commanded"], dtype=float)
        trajectory: dict[str, Any] = {
            "source": "robot",
            "robot": (metrics.get("robot") or {}).get("name"),
            "frame": "world",
            "units": "m",
            "executed": np.asarray(saved["executed"], dtype=float),
        }
    else:
        key = "generalised" if "generalised" in saved else "generated"
        times = np.asarray(saved["generated_times"], dtype=float)
        plan = np.asarray(saved[key], dtype=float)
        trajectory = {
            "source": f"planned ({key})",
            "robot": None,
            "frame": "dataset",
            "units": str(metrics.get("units") or ""),
            "executed": None,
        }
    _check_path(run_dir, times, plan, trajectory["executed"])
    times = times - times[0]
    joints = saved.get("executed_joints")
    if joints is not None and (np.shape(joints)[0] != len(times) or not np.isfinite(joints).all()):
        raise DataError(
            f"{run_dir / TRAJECTORIES_FILE}: executed_joints do not match the executed samples "
            "(or hold NaN); re-run the run that wrote it"
        )
    names = saved.get("joint_names")
    trajectory.update(
        time_s=times,
        commanded=plan,
        velocities=_velocities(plan, times),
        joints=None if joints is None else np.asarray(joints, dtype=float),
        joint_names=None if names is None else [str(n) for n in names],
    )
    return trajectory


def _column(axis: str, units: str, per_second: bool = False) -> str:
    """``x_m``, ``vx_m_s``: the axis (``v`` before it for a velocity) and its unit."""
    name = f"v{axis}" if per_second else axis
    unit = f"{units}_s" if per_second and units else units
    return f"{name}_{unit}" if unit else name


def write_csv(trajectory: dict[str, Any], out: Path) -> list[Path]:
    """``cartesian.csv`` and, with joint angles, ``joints.csv`` in ``out``."""
    plan, units = trajectory["commanded"], trajectory["units"]
    axes = AXES[: plan.shape[1]] if plan.shape[1] <= 3 else [f"q{i}" for i in range(plan.shape[1])]
    header = ["time_s", *(_column(a, units) for a in axes)]
    header += [_column(a, units, per_second=True) for a in axes]
    columns = [trajectory["time_s"][:, None], plan, trajectory["velocities"]]
    if trajectory["executed"] is not None:
        header += [_column(f"executed_{a}", units) for a in axes]
        columns.append(trajectory["executed"][:, : plan.shape[1]])
    written = [_write_rows(out / "cartesian.csv", header, np.hstack(columns))]
    joints = trajectory["joints"]
    if joints is not None:
        names = trajectory["joint_names"] or [f"joint_{i}" for i in range(joints.shape[1])]
        rates = _velocities(joints, trajectory["time_s"])
        header = ["time_s", *(f"{n}_rad" for n in names), *(f"{n}_rad_s" for n in names)]
        rows = np.hstack([trajectory["time_s"][:, None], joints, rates])
        written.append(_write_rows(out / "joints.csv", header, rows))
    return written


def _write_rows(path: Path, header: list[str], rows: np.ndarray) -> Path:
    with atomic_path(path) as tmp, tmp.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows([[f"{v:.9g}" for v in row] for row in rows])
    return path


def write_json(trajectory: dict[str, Any], out: Path) -> list[Path]:
    """``trajectory.json`` in ``out``: a ``JointTrajectory``-like ``joint_trajectory`` (when
    the run has joint angles) beside the ``cartesian`` block."""
    times = trajectory["time_s"]
    document: dict[str, Any] = {
        "format": FORMAT,
        "source": trajectory["source"],
        "robot": trajectory["robot"],
        "cartesian": {
            "frame": trajectory["frame"],
            "units": trajectory["units"],
            "time_s": times.tolist(),
            "positions": trajectory["commanded"].tolist(),
            "velocities": trajectory["velocities"].tolist(),
            "executed": None if trajectory["executed"] is None else trajectory["executed"].tolist(),
        },
        "joint_trajectory": None,
    }
    joints = trajectory["joints"]
    if joints is not None:
        rates = _velocities(joints, times)
        document["joint_trajectory"] = {
            "joint_names": trajectory["joint_names"],
            "points": [
                {"time_from_start": _duration(t), "positions": q.tolist(), "velocities": v.tolist()}
                for t, q, v in zip(times, joints, rates, strict=True)
            ],
        }
    path = out / "trajectory.json"
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(document, indent=1))
    return [path]


def _duration(seconds: float) -> dict[str, int]:
    """``seconds`` as ROS 2's ``builtin_interfaces/Duration`` (``sec``, ``nanosec``), the type
    of ``JointTrajectoryPoint.time_from_start`` (ROS 1's ``secs``, ``nsecs`` hold the same)."""
    nanoseconds = int(round(float(seconds) * 1e9))
    return {"sec": nanoseconds // 1_000_000_000, "nanosec": nanoseconds % 1_000_000_000}


def export(run_dir: Path | str, fmt: str = "csv", out: Path | str | None = None) -> list[Path]:
    """Write ``run_dir``'s trajectory as ``fmt`` (csv or json) into ``out`` (default
    ``run_dir/export``); the files written."""
    if fmt not in FORMATS:
        raise ConfigError(f"format={fmt!r}: use one of {', '.join(FORMATS)}")
    run_dir = Path(run_dir)
    trajectory = trajectory_of(run_dir)
    if out is not None and not str(out).strip():
        raise ConfigError("out= is empty: give the folder to write the export into")
    folder = Path(out) if out is not None else run_dir / EXPORT_DIR
    try:
        own_folder(folder)
        for old in EXPORTED:  # an earlier export's files would mix with this one's
            remove_own(folder / old)
        return (write_csv if fmt == "csv" else write_json)(trajectory, folder)
    except OutputError:
        raise
    except OSError as err:  # a folder that cannot be made or written: one line
        raise OutputError(f"cannot write the export into {folder} ({err.strerror or err})") from err


def main(argv: list[str]) -> int:
    """``lfdkit export RUN_DIR [format=csv|json] [out=DIR]``."""
    from lfdkit.names import did_you_mean

    usage = "usage: lfdkit export RUN_DIR [format=csv|json] [out=DIR]"
    if not argv or not names_a_folder(argv[0]):
        raise ConfigError(f"{usage} (the run dir first)")
    settings: dict[str, str] = {}
    for word in argv[1:]:
        key, sep, value = word.partition("=")
        if not sep:
            raise ConfigError(f"'{word}' is not KEY=VALUE; {usage}")
        if key not in KEYS:
            raise ConfigError(f"lfdkit export has no key '{key}'.{did_you_mean(key, KEYS)} {usage}")
        settings[key] = value
    written = export(argv[0], settings.get("format", "csv"), settings.get("out"))
    for path in written:
        print(path)
    return 0
