"""``lfdkit record --task lift|stack|door``: scripted robosuite demonstrations to an HDF5 file.

Demonstration ``i`` (from 0) is one run of the scripted demonstrator of the task
(:func:`lfdkit.manipulation.demonstrator.demonstrate`) at env seed ``--seed + i``: the seed
fixes both the object placement and the demonstration's human-like variation, so the same
command writes the same file. Each demonstration's outcome (robosuite's own success check) is
printed as it ends, then a one-line summary.

The file is robomimic's layout (:mod:`lfdkit.manipulation.robomimic_io`): the grip-site pose,
the gripper, the arm's joints, the actions, the MuJoCo states and every object's pose per
control step (20 Hz). Failed demonstrations are left out unless ``--include-failed``; the
success rate of all of them is kept in the file's attributes. The ``files`` dataset reads it
(``dataset=files dataset.path=<folder holding it> dataset.units=m``), and
:func:`~lfdkit.manipulation.robomimic_io.read_hdf5` gives the full episodes back.

``lfdkit record`` without ``--task`` records handwriting instead (:mod:`lfdkit.robots.record`);
the options both modes have (``--n-demos``, ``--seed``, ``--variation``, ``--overwrite``) mean
the same in both.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Literal

from lfdkit.atomic import atomic_path, kind_of
from lfdkit.errors import ConfigError, DataError
from lfdkit.record_overrides import KeyParser
from lfdkit.schema import MAX_SEED, Config, param

#: The task names ``--task`` takes, and robosuite's.
TASK_NAMES = {"lift": "Lift", "stack": "Stack", "door": "Door"}
HDF5_SUFFIXES = (".hdf5", ".h5")
#: Handwriting options that mean nothing for a manipulation task (refused with a hint).
HANDWRITING_ONLY = (
    "--labels",
    "--robot",
    "--size-mm",
    "--duration-s",
    "--sensor-noise-mm",
    "--spike-rate",
    "--spike-mm",
    "--rate-hz",
    "--origin",
    "--orientation-deg",
    "--set",
)


class _Parser(KeyParser):
    """An argument parser whose errors are one-line :class:`ConfigError`s (``lfdkit: error:
    record: ...``), as every other bad value of the command."""

    def error(self, message: str) -> typing.NoReturn:
        raise ConfigError(f"record: {message} (lfdkit record --task lift --help)")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="lfdkit record",
        usage="lfdkit record --task {lift,stack,door} (OUT | --out OUT) [options]",
        description=(
            "Record scripted robosuite demonstrations (UR5e) to a robomimic-layout HDF5 file."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("out", type=Path, nargs="?", help="the .hdf5 file (or give --out)")
    parser.add_argument(
        "--out", dest="out_option", type=Path, metavar="OUT", help="the .hdf5 file to write"
    )
    parser.add_argument("--task", required=True, help="lift, stack or door")
    parser.add_argument("--n-demos", type=int, default=10, help="demonstrations to run")
    parser.add_argument("--seed", type=int, default=0, help="env seed of the first demo")
    parser.add_argument("--variation", type=float, default=1.0, help="human-like variation")
    parser.add_argument(
        "--include-failed", action="store_true", help="write failed demonstrations too"
    )
    parser.add_argument("--overwrite", action="store_true", help="replace an existing file")
    return parser


@dataclass(frozen=True)
class ManipulationRecordConfig(Config):
    """``lfdkit record --task``'s options, checked as every config value is
    (:mod:`lfdkit.schema`)."""

    owner: ClassVar[str] = "record"

    task: Literal["lift", "stack", "door"] = param("lift", "the robosuite task")
    n_demos: int = param(10, "demonstrations to run", ge=1, le=100_000)
    seed: int = param(0, "env seed of the first demonstration (then seed + 1, ...)")
    variation: float = param(1.0, "human-like variation", ge=0, le=10)
    include_failed: bool = param(False, "write failed demonstrations too")

    def check(self) -> None:
        if self.seed + self.n_demos - 1 > MAX_SEED:
            self.fail(
                f"--seed {self.seed} with --n-demos {self.n_demos} runs past the largest seed "
                f"{MAX_SEED}; give a smaller --seed"
            )

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> ManipulationRecordConfig:
        """The options of ``args``; a bad value is a :class:`ConfigError` naming its flag."""
        from lfdkit.robots.record import options_from_flags

        values = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls)}
        return options_from_flags(cls, {**values, "task": str(values["task"]).lower()})


def wants_manipulation(argv: list[str]) -> bool:
    """Whether ``lfdkit record``'s arguments ask for a manipulation task (``--task``)."""
    return any(arg == "--task" or arg.startswith("--task=") for arg in argv)


def _parse(argv: list[str]) -> tuple[argparse.Namespace, Path]:
    """The arguments and the output file; a handwriting option, a stray word, no output or
    two outputs is a :class:`ConfigError`."""
    args, unknown = _parser().parse_known_args(argv)
    for word in unknown:
        flag = word.split("=", 1)[0]
        if flag in HANDWRITING_ONLY:
            raise ConfigError(
                f"record: {flag} is a handwriting option; with --task the scripted robosuite "
                "demonstrator runs (lfdkit record --task lift --help)"
            )
        raise ConfigError(
            f"record: unrecognised argument {word!r} (lfdkit record --task lift --help)"
        )
    if args.out is not None and args.out_option is not None:
        raise ConfigError(f"record: two output files given ({args.out}, out={args.out_option})")
    out = args.out if args.out is not None else args.out_option
    if out is None:
        raise ConfigError("record: give the output file, e.g. --out lift.hdf5")
    return args, out


def check_out(out: Path, overwrite: bool) -> None:
    """``out`` can take the HDF5 file: not a folder or other non-file, not an existing file
    unless ``overwrite``, named ``.hdf5`` / ``.h5``, in a folder (or where one can be made)."""
    if out.exists() or out.is_symlink():
        mode = os.lstat(out).st_mode
        if out.is_dir() or not out.is_file():
            raise ConfigError(
                f"record: {out} is {kind_of(mode)}, not a file; give the .hdf5 file to write"
            )
        if not overwrite:
            raise ConfigError(f"record: {out} exists; pass --overwrite to replace it")
    if out.suffix.lower() not in HDF5_SUFFIXES:
        raise ConfigError(
            f"record: {out} does not end in .hdf5 or .h5; the files dataset picks the reader "
            "by the suffix (e.g. --out lift.hdf5)"
        )
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(
                    f"record: {parent} is {kind_of(os.stat(parent).st_mode)}, not a folder; "
                    f"{out.name} cannot be written in it"
                )
            break


def main(argv: list[str]) -> int:
    """Record ``--n-demos`` demonstrations of ``--task`` to the HDF5 file; the exit code: 0
    when a file was written, 1 when no demonstration succeeded (nothing written)."""
    args, out = _parse(argv)
    options = ManipulationRecordConfig.from_args(args)
    check_out(out, args.overwrite)
    from lfdkit.manipulation import env as envs
    from lfdkit.manipulation.demonstrator import demonstrate
    from lfdkit.manipulation.robomimic_io import env_args, write_hdf5

    task = TASK_NAMES[options.task]
    started = time.perf_counter()
    env = envs.make_env(task, options.seed)
    episodes = []
    for index in range(options.n_demos):
        seed = options.seed + index
        episode = demonstrate(task, seed, variation=options.variation, env=env)
        episodes.append(episode)
        print(
            f"{task} demo {index} (seed {seed}): {'success' if episode.success else 'FAILED'}, "
            f"{episode.n_steps} steps ({episode.n_steps / envs.CONTROL_FREQ:.1f} s), "
            f"{episode.info.get('attempts', 1)} attempt(s), {episode.info['wall_s']:.1f} s wall",
            flush=True,
        )
    n_succeeded = sum(episode.success for episode in episodes)
    elapsed = time.perf_counter() - started
    rate = f"{n_succeeded} of {len(episodes)} {task} demonstrations succeeded"
    if not n_succeeded and not options.include_failed:
        print(f"{rate}; nothing written to {out} ({elapsed:.1f} s)", file=sys.stderr)
        return 1
    settings = {**dataclasses.asdict(options), "task": task}
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(out) as tmp:
            summary = write_hdf5(
                tmp,
                episodes,
                task,
                include_failed=options.include_failed,
                env_arguments=env_args(task),
                attributes={"recording": settings},
            )
    except OSError as err:
        raise DataError(f"record: could not write {out} ({err.strerror or err})") from err
    print(f"{rate}; {summary['n_written']} written to {out} ({elapsed:.1f} s)")
    return 0
