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

With ``--task lift|stack|door`` the command records robosuite manipulation demonstrations to
one HDF5 file instead (:mod:`lfdkit.manipulation.record`).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np

from lfdkit.atomic import atomic_path, kind_of, own_folder, write_text
from lfdkit.errors import ConfigError
from lfdkit.schema import Config, param
from lfdkit.types import Demonstration

#: Recording plane: tilted like a writing board, so the SVD plane fit has work to do.
DEFAULT_ORIGIN = (0.0, 0.0, 0.9)
DEFAULT_ORIENTATION_DEG = (20.0, -15.0, 90.0)
C = TypeVar("C", bound=Config)
DEMO_SUFFIXES = (".npz", ".csv", ".npy", ".hdf5", ".h5")  # what the files dataset reads


def _parser() -> argparse.ArgumentParser:
    from lfdkit.record_overrides import KeyParser

    parser = KeyParser(
        prog="lfdkit record",
        description="Record handwriting demonstrations written by a (simulated) robot.",
        epilog=(
            "With --task lift|stack|door it records scripted robosuite manipulation "
            "demonstrations to an HDF5 file instead: lfdkit record --task lift --help"
        ),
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


@dataclass(frozen=True)
class RecordConfig(Config):
    """``lfdkit record``'s options, checked as every config value is (:mod:`lfdkit.schema`):
    finite numbers, seeds in ``[0, 2**32 - 1]``, ranges."""

    owner: ClassVar[str] = "record"

    labels: list[str] = param(("A", "G", "X"), "characters, each once")
    n_demos: int = param(7, "demonstrations per character", ge=1)
    robot: str = param("ur5e", "ur5e (simulated) or kinematic (ideal)")
    size_mm: float = param(40.0, "character height", ge=1e-6, le=1e9)
    duration_s: float = param(2.0, "mean human duration", gt=0)
    variation: float = param(1.0, "human-like variation", ge=0)
    sensor_noise_mm: float = param(0.15, "white noise, std", ge=0)
    spike_rate: float = param(0.02, "fraction of samples", ge=0, lt=0.5)
    spike_mm: float = param(12.0, "smallest spike size", ge=0)
    rate_hz: int = param(100, "pen samples per second", ge=1)
    seed: int = param(0, "same seed, same recordings")
    origin: list[float] = param(DEFAULT_ORIGIN, "world position (m) of the characters' origin")
    orientation_deg: list[float] = param(DEFAULT_ORIENTATION_DEG, "the board's rotation")

    def check(self) -> None:
        from lfdkit.datasets.handwriting import TEMPLATES

        unknown = [label for label in self.labels if label not in TEMPLATES]
        if unknown:
            self.fail(f"no handwriting template for {unknown}; available: {sorted(TEMPLATES)}")
        twice = sorted({label for label in self.labels if self.labels.count(label) > 1})
        if twice:
            self.fail(f"labels: {twice} given more than once; give each character once")

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> RecordConfig:
        """The options of ``args``; a bad value is a :class:`ConfigError` naming its flag."""
        return options_from_flags(
            cls, {f.name: getattr(args, f.name) for f in dataclasses.fields(cls)}
        )


def options_from_flags(cls: type[C], values: dict[str, Any]) -> C:
    """``cls(**values)``, a config of command-line options (``n_demos`` from ``--n-demos``),
    checked as every config value is; a bad value is a :class:`ConfigError` naming its flag."""
    try:
        return cls(**values)
    except ConfigError as err:
        message = str(err)
        for name in values:
            flag = f"--{name.replace('_', '-')}"
            message = message.replace(f"parameter '{name}'", flag)
            message = message.replace(f": {name} must", f": {flag} must")
        raise ConfigError(message) from err


def _robot_params(args: argparse.Namespace, options: RecordConfig) -> dict[str, Any]:
    params: dict[str, Any] = {
        "origin": list(options.origin),
        "orientation_deg": list(options.orientation_deg),
        "scale": 0.001,
        "timing": "demonstration",
        "control_freq": options.rate_hz,
    }
    if options.robot == "ur5e":
        params["camera_frames"] = 0
    for item in args.set:
        params.update(_set_value(item))
    return params


def _set_value(item: str) -> dict[str, Any]:
    """``--set KEY=VALUE`` as ``{KEY: value}``, the value parsed as on the ``lfdkit`` command
    line (Hydra's grammar: ``1e-3`` is a float, ``[0, 1]`` a list)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    key, sep, _ = item.partition("=")
    if not sep or not key.strip():
        raise ConfigError(f"record: a robot parameter is robot.KEY=VALUE, got {item!r}")
    try:
        override = OverridesParser.create().parse_override(item.strip())
    except HydraException as err:
        raise ConfigError(f"record: robot.{item}: {' '.join(str(err).split())}") from err
    if override.is_sweep_override() or override.is_delete():
        raise ConfigError(f"record: robot.{item} gives several values; give one")
    return {override.get_key_element(): override.value()}


def _check_out(out: Path, names: list[str], overwrite: bool) -> None:
    if not out.exists() and not out.is_symlink():
        return
    if not out.is_dir():
        raise ConfigError(
            f"record: {out} is {kind_of(os.lstat(out).st_mode)}, not a folder; give the "
            "folder the recordings go to"
        )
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
    """Record demonstrations as ``<out>/<label>_<index>.npz`` (with ``--task``: robosuite
    manipulation demonstrations, :func:`lfdkit.manipulation.record.main`); returns the exit
    code."""
    from lfdkit.manipulation import record as manipulation

    if manipulation.wants_manipulation(argv):
        return manipulation.main(argv)
    from lfdkit.datasets.handwriting import corrupt, template, vary
    from lfdkit.discovery import load_plugins
    from lfdkit.registry import ROBOTS

    args = _parser().parse_args(argv)
    options = RecordConfig.from_args(args)
    names = [f"{label}_{i:02d}.npz" for label in options.labels for i in range(options.n_demos)]
    _check_out(args.out, names, args.overwrite)
    load_plugins()
    params = _robot_params(args, options)
    robot = ROBOTS.build(options.robot, params)
    if not hasattr(robot, "plane"):
        raise ConfigError(
            f"record: robot '{options.robot}' does not draw on a plane; use ur5e or kinematic"
        )
    own_folder(args.out)
    motion_rng = np.random.default_rng(options.seed)
    sensor_rng = np.random.default_rng([options.seed, 1])
    started = time.perf_counter()
    demos = []
    for label in options.labels:
        path = template(label, 2000, options.size_mm)
        for index in range(options.n_demos):
            positions, times = vary(path, motion_rng, 1000, options.duration_s, options.variation)
            source = f"record:{label}#{index}"
            execution = robot.execute(Demonstration(positions, times, label, "mm", source))
            executed_mm = 1000.0 * execution.executed
            reading = corrupt(
                executed_mm,
                sensor_rng,
                options.sensor_noise_mm,
                options.spike_rate,
                options.spike_mm,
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
