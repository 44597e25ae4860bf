"""``lfdkit record``: the simulated UR5e writes handwriting, and its pen path is recorded.

Each demonstration is one human-like repetition of a built-in character
(:func:`lfdkit.datasets.handwriting.template` and :func:`~lfdkit.datasets.handwriting.vary`),
written by a drawing robot (``ur5e`` or ``kinematic``) on a plane in its workspace with the
repetition's own pace (``timing: demonstration``). The executed pen-tip path, in millimetres in
the world frame, is read at every control step (``--rate-hz``, 100 by default) like a sensor
would: with white noise and sparse spike outliers.

One file per demonstration, ``<out>/<label>_<index>.npz``, with ``positions`` ``(n, 3)`` mm (the
sensor reading), ``times`` ``(n,)`` s, ``label``, and for checking ``true_positions`` (the
executed path without sensor errors) and ``commanded`` (both ``(n, 3)`` mm). The ``files``
dataset reads the folder (``dataset=files dataset.path=<out> dataset.units=mm``) and
``preprocess=robot3d`` cleans it. ``recording.json`` beside them holds the settings.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from lfdkit.atomic import atomic_path, write_text
from lfdkit.errors import ConfigError
from lfdkit.types import Demonstration

#: Recording plane: tilted like a writing board, so the SVD plane fit has work to do.
DEFAULT_ORIGIN = (0.0, 0.0, 0.9)
DEFAULT_ORIENTATION_DEG = (20.0, -15.0, 90.0)
DEMO_SUFFIXES = (".npz", ".csv", ".npy")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lfdkit record",
        description="Record handwriting demonstrations written by a (simulated) robot.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("out", type=Path, help="folder for <label>_<index>.npz files")
    parser.add_argument("--labels", nargs="+", default=["A", "G", "X"], help="characters")
    parser.add_argument("--n-demos", type=int, default=7, help="demonstrations per character")
    parser.add_argument("--robot", default="ur5e", help="ur5e (simulated) or kinematic (ideal)")
    parser.add_argument("--size-mm", type=float, default=40.0, help="character height")
    parser.add_argument("--duration-s", type=float, default=2.0, help="mean human duration")
    parser.add_argument("--variation", type=float, default=1.0, help="human-like variation")
    parser.add_argument("--sensor-noise-mm", type=float, default=0.15, help="white noise, std")
    parser.add_argument("--spike-rate", type=float, default=0.02, help="fraction of samples")
    parser.add_argument("--spike-mm", type=float, default=12.0, help="smallest spike size")
    parser.add_argument("--rate-hz", type=int, default=100, help="pen samples per second")
    parser.add_argument("--seed", type=int, default=0, help="same seed, same recordings")
    parser.add_argument(
        "--origin",
        type=float,
        nargs=3,
        default=list(DEFAULT_ORIGIN),
        metavar=("X", "Y", "Z"),
        help="world position (m) of the characters' origin on the board",
    )
    parser.add_argument(
        "--orientation-deg",
        type=float,
        nargs=3,
        default=list(DEFAULT_ORIENTATION_DEG),
        metavar=("ROLL", "PITCH", "YAW"),
        help="the board's rotation (extrinsic x-y-z, degrees)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="another robot parameter, e.g. --set max_speed=0.1 --set camera_frames=0",
    )
    parser.add_argument("--overwrite", action="store_true", help="replace files of the same name")
    return parser


def _robot_params(args: argparse.Namespace) -> dict[str, Any]:
    params: dict[str, Any] = {
        "origin": list(args.origin),
        "orientation_deg": list(args.orientation_deg),
        "scale": 0.001,
        "timing": "demonstration",
        "control_freq": args.rate_hz,
    }
    if args.robot == "ur5e":
        params["camera_frames"] = 0
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"record: --set needs KEY=VALUE, got {item!r}")
        params[key.strip()] = yaml.safe_load(value)
    return params


def _check_options(args: argparse.Namespace) -> None:
    from lfdkit.datasets.handwriting import TEMPLATES

    unknown = [label for label in args.labels if label not in TEMPLATES]
    if unknown:
        raise ConfigError(
            f"record: no handwriting template for {unknown}; available: {sorted(TEMPLATES)}"
        )
    if args.n_demos < 1 or args.size_mm <= 0 or args.duration_s <= 0 or args.variation < 0:
        raise ConfigError(
            "record: --n-demos must be >= 1, --size-mm and --duration-s > 0, --variation >= 0"
        )
    if args.sensor_noise_mm < 0 or args.spike_mm < 0 or not 0 <= args.spike_rate < 0.5:
        raise ConfigError(
            "record: --sensor-noise-mm and --spike-mm must be >= 0, --spike-rate in [0, 0.5)"
        )


def _check_out(out: Path, names: list[str], overwrite: bool) -> None:
    if not out.exists():
        return
    existing = sorted(p.name for p in out.iterdir() if p.suffix.lower() in DEMO_SUFFIXES)
    foreign = [name for name in existing if name not in names]
    clashing = [name for name in existing if name in names]
    if foreign or (clashing and not overwrite):
        shown = (foreign or clashing)[:5]
        raise ConfigError(
            f"record: {out} already holds demonstration files ({', '.join(shown)}"
            f"{', ...' if len(foreign or clashing) > 5 else ''}), which the files dataset would "
            "read with the new ones; choose an empty folder"
            + ("" if foreign else " or pass --overwrite")
        )


def main(argv: list[str]) -> int:
    """Record demonstrations as ``<out>/<label>_<index>.npz``; returns the exit code."""
    from lfdkit.datasets.handwriting import corrupt, template, vary
    from lfdkit.discovery import load_plugins
    from lfdkit.registry import ROBOTS

    args = _parser().parse_args(argv)
    _check_options(args)
    names = [f"{label}_{i:02d}.npz" for label in args.labels for i in range(args.n_demos)]
    _check_out(args.out, names, args.overwrite)
    load_plugins()
    params = _robot_params(args)
    robot = ROBOTS.build(args.robot, params)
    if not hasattr(robot, "plane"):
        raise ConfigError(
            f"record: robot '{args.robot}' does not draw on a plane; use ur5e or kinematic"
        )
    args.out.mkdir(parents=True, exist_ok=True)
    motion_rng = np.random.default_rng(args.seed)
    sensor_rng = np.random.default_rng([args.seed, 1])
    started = time.perf_counter()
    demos = []
    for label in args.labels:
        path = template(label, 2000, args.size_mm)
        for index in range(args.n_demos):
            positions, times = vary(path, motion_rng, 1000, args.duration_s, args.variation)
            source = f"record:{label}#{index}"
            execution = robot.execute(Demonstration(positions, times, label, "mm", source))
            executed_mm = 1000.0 * execution.executed
            reading = corrupt(
                executed_mm, sensor_rng, args.sensor_noise_mm, args.spike_rate, args.spike_mm
            )
            name = f"{label}_{index:02d}.npz"
            with atomic_path(args.out / name) as tmp:
                np.savez(
                    tmp,
                    positions=reading,
                    times=execution.times,
                    label=np.array(label),
                    true_positions=executed_mm,
                    commanded=1000.0 * execution.commanded,
                )
            rms = execution.info["tracking_rms_mm"]
            print(
                f"{name}: {len(reading)} samples over {execution.times[-1]:.2f} s, "
                f"tracking RMS {rms:.2f} mm",
                flush=True,
            )
            demos.append({"file": name, "n_points": len(reading), **execution.info})
    elapsed = time.perf_counter() - started
    settings = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    summary = {"settings": settings, "robot": params, "wall_s": elapsed, "demos": demos}
    write_text(args.out / "recording.json", json.dumps(summary, indent=2) + "\n")
    print(f"{len(demos)} demonstrations in {args.out} ({elapsed:.1f} s)")
    return 0
