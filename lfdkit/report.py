"""The report a run leaves in its output directory.

* ``metrics.json``: nested metrics (``reproduction.mse``, ``generation_ms``, ...) and
  ``status``: ``complete``, or ``incomplete`` for a run stopped by Ctrl-C/SIGTERM (then
  ``interrupted`` says when and how to resume, and nothing else of the report is final).
  Written last, through a temporary file and a rename: a directory without it is not a
  finished report (a run that was killed, or is still running).
* ``trajectories.npz``: ``demos`` ``(n_demos, n_points, n_dims)``, ``generated``
  ``(n_points, n_dims)`` and, when those stages ran, ``generalised``, ``commanded`` and
  ``executed``; all in the dataset's own units after inverse transforms (robot paths in metres).
  Trajectories that carry channels add ``generated_orientations`` (xyzw), ``generated_gripper``,
  ``generated_joints`` (and ``generalised_*``; :func:`lfdkit.pipeline.channel_arrays`).
* ``figures/*.png``: demonstrations with the learned trajectory; for 3D input the raw points,
  clipped outliers and fitted plane; the generalised trajectory; the robot's paths.
* ``config.yaml``, ``preprocess_state.npz`` and ``learner/``: what
  :meth:`lfdkit.Pipeline.from_run_dir` needs to generate again without the data.
"""

from __future__ import annotations

import fcntl
import json
import logging
import math
import os
import shlex
import socket
import stat
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lfdkit.archive import read_npz
from lfdkit.atomic import (
    UNWRITABLE,
    atomic_path,
    check_target,
    discard,
    in_the_way,
    kind_of,
    own_folder,
    remove_own,
    remove_stale,
    replace_folder,
    unwritable,
)
from lfdkit.atomic import write_text as write_text_atomic
from lfdkit.config import override
from lfdkit.errors import ConfigError, DataError
from lfdkit.reading import read_json
from lfdkit.rundir import (
    CONFIG_FILE,
    EXPORT_DIR,
    FIGURES_DIR,
    LEARNER_DIR,
    METRICS_FILE,
    PREPROCESS_STATE,
    TRAJECTORIES_FILE,
)

if TYPE_CHECKING:
    from lfdkit.interrupt import RunInterrupted
    from lfdkit.pipeline import RunResult

log = logging.getLogger(__name__)

#: Held by the run writing into a directory (pid, host, start time), removed when it ends.
LOCK_FILE = ".lfdkit.lock"
COMPLETE, INCOMPLETE = "complete", "incomplete"
UNFINISHED, DAMAGED = "unfinished", "damaged"
#: Directories this process holds (:func:`claim` is re-entrant), with their lock's descriptor.
_HELD: dict[Path, int] = {}


class DirectoryInUse(ConfigError):
    """Another live lfdkit run is writing into the directory."""


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def write_json_atomic(path: Path, data: Any) -> None:
    """Write ``data`` as JSON to ``path`` through a temporary file and a rename."""
    write_text_atomic(path, json.dumps(_jsonable(data), indent=2, sort_keys=False))


def save_npz_atomic(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write ``arrays`` as ``.npz`` to ``path`` through a temporary file and a rename."""
    with atomic_path(path) as tmp:
        np.savez(tmp, **arrays)


def _open_lock(lock: Path) -> int:
    """A descriptor of the regular file ``lock``, created if missing; never through a link,
    never waiting on a FIFO. :class:`OutputError` naming ``lock`` when a link, a folder or a
    FIFO stands there."""
    flags = os.O_CREAT | os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
    try:
        fd = os.open(lock, flags, 0o644)
    except OSError as err:
        try:
            found = kind_of(os.lstat(lock).st_mode)
        except OSError:
            found = None
        if found is not None and found != "a regular file":
            raise in_the_way(lock, found, "lock file") from err
        if err.errno in UNWRITABLE:
            raise unwritable(lock, err) from err
        raise
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise in_the_way(lock, kind_of(mode), "lock file")
    return fd


def _lock(lock: Path, out: Path) -> int:
    """An open descriptor of ``lock`` holding an exclusive ``flock``, with this process's
    pid, host and start time written in it; :class:`DirectoryInUse` naming the holder when
    another process has it. The kernel drops the lock when its holder dies, so a lock file
    left by a killed run is free, and two processes can never both take it over."""
    me = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}
    while True:
        fd = _open_lock(lock)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = json.loads(os.pread(fd, 4096, 0) or b"{}")
            except (OSError, ValueError):
                holder = {}
            os.close(fd)
            holder = holder if isinstance(holder, dict) else {}
            raise DirectoryInUse(
                f"{out} is being written by another lfdkit run (pid {holder.get('pid')} on "
                f"{holder.get('host')}); give this run its own directory (hydra.run.dir=...)"
            ) from None
        try:  # the holder may have removed the file between our open and our flock
            current = os.lstat(lock).st_ino
        except FileNotFoundError:
            current = None
        if current == os.fstat(fd).st_ino:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(me).encode())
    except OSError as err:
        os.close(fd)
        if err.errno in UNWRITABLE:
            raise unwritable(lock, err) from err
        raise
    return fd


@contextmanager
def claim(out: Path) -> Iterator[None]:
    """Hold ``out`` for one run: a second run writing into the same directory at the same
    time stops with a :class:`ConfigError` before it writes anything of its own.

    The lock is an ``flock`` on ``out/.lfdkit.lock`` (see :func:`_lock`). Taking it removes the
    temporary files that killed runs left in ``out`` (:func:`lfdkit.atomic.remove_stale`).
    Claiming a directory this process already holds is a no-op.
    """
    out = Path(out).resolve()
    if out in _HELD:
        yield
        return
    own_folder(out)
    lock = out / LOCK_FILE
    _HELD[out] = _lock(lock, out)
    try:
        for stale in remove_stale(out):
            log.warning("removed %s, left half-written by a run that was killed", stale)
        yield
    finally:
        lock.unlink(missing_ok=True)
        os.close(_HELD.pop(out))


def release_all() -> None:
    """Remove the locks of every directory this process holds (before it exits abruptly)."""
    for out in list(_HELD):
        (out / LOCK_FILE).unlink(missing_ok=True)
        os.close(_HELD.pop(out))


def flatten(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``."""
    flat: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


#: The scores a finished report must hold as finite numbers (dotted prefixes of flatten()).
SCORES = ("reproduction.", "generalisation.", "robot.", "generation_ms")


def _finite(value: Any) -> bool:
    """Whether ``value`` holds no NaN, inf or null: numbers finite, lists of them too; labels
    (strings, booleans) count as finite."""
    if value is None:
        return False
    if isinstance(value, (list, tuple)):
        return all(_finite(v) for v in value)
    if isinstance(value, float):
        return math.isfinite(value)
    return True


def _number(value: Any) -> bool:
    """Whether ``value`` is one finite real number (not a boolean, a string or a list)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _is_number_key(key: str) -> bool:
    """Whether the score ``key`` must hold one number: every reproduction score and the
    generation time, and anywhere else a metric's name (``generalisation.dca``,
    ``robot.demo_procrustes``) or a unit (``*_mm``, ``*_ms``, ``*_s``) ending its last part."""
    from lfdkit.metrics.trajectory import FUNCTIONS

    if key.startswith("reproduction.") or key == "generation_ms":
        return True
    last = key.rsplit(".", 1)[-1]
    return last.endswith(("_mm", "_ms", "_s")) or any(
        last == name or last.endswith(f"_{name}") for name in FUNCTIONS
    )


def unscored(metrics: dict[str, Any]) -> list[str]:
    """The keys of :data:`SCORES` in ``metrics`` whose values are not finite numbers (NaN or
    inf, ``null`` in a ``metrics.json``, also inside lists; a string or a list where one
    number belongs, :func:`_is_number_key`); a report with any is not complete. Labels
    (``*.name``, ``generalisation.off_chord``, booleans) and points (``generalisation.task``)
    are not scores."""
    return [
        key
        for key, value in flatten(metrics).items()
        if key.startswith(SCORES)
        and not (_number(value) if _is_number_key(key) else _finite(value))
    ]


def objective_value(cfg: dict[str, Any], metrics: dict[str, Any]) -> float | None:
    """The value a sweeper minimises: ``objective: reproduction.dtw`` in the config names a
    number of ``metrics`` by its dotted path (``None`` without one)."""
    name = cfg.get("objective")
    if not name:
        return None
    flat = flatten(metrics)
    numbers = sorted(
        k for k, v in flat.items() if isinstance(v, (int, float)) and not isinstance(v, bool)
    )
    if name not in numbers:
        raise ConfigError(
            f"objective '{name}' is not a numeric metric of this run; use one of {numbers}"
        )
    return float(flat[name])


#: ``report.figures``: every figure, none, only ``overview.png``, or ``auto`` (the default):
#: every figure in a single run, only ``overview.png`` in each job of a multirun (whose
#: summary draws the study's own figure), so that figures do not dominate a sweep.
FIGURE_MODES = ("auto", "true", "false", "overview")


def figure_mode(cfg: Any, multirun: bool = False) -> str:
    """``all``, ``overview`` or ``none``: what a run with config ``cfg`` draws
    (``report.figures``, :data:`FIGURE_MODES`); a bad value raises :class:`ConfigError`."""
    value = (cfg.get("report") or {}).get("figures", "auto")
    text = str(value).lower() if isinstance(value, (bool, str)) else None
    if text not in FIGURE_MODES:
        raise ConfigError(
            f"report.figures = {value!r} should be one of {', '.join(FIGURE_MODES)} (auto: "
            "every figure in a single run, only overview.png in each job of a multirun)"
        )
    if text == "auto":
        return "overview" if multirun else "all"
    return {"true": "all", "false": "none"}.get(text, text)


def draws_figures(cfg: Any) -> bool:
    """Whether a run with config ``cfg`` draws any figure (``report.figures``)."""
    return figure_mode(cfg) != "none"


#: What :func:`begin` removes of an earlier report in ``figures/`` and ``export/``: the files
#: lfdkit writes there (nothing else a user may have put in them).
STALE_SUFFIXES = (".png", ".gif", ".csv", ".json")


def begin(out: Path, cfg: dict[str, Any]) -> None:
    """Start a report in ``out``: ``config.yaml`` written (what an interrupted or failed run
    leaves, and what resuming matches); an earlier report's ``metrics.json`` (not final yet),
    trajectories, preprocessing state, figures and export removed, so that nothing of it is
    read as this run's."""
    import yaml

    own_folder(out)
    remove_own(out / METRICS_FILE)
    # An earlier run's report in the same dir (a fixed hydra.run.dir): its figures and its
    # export would sit beside this run's metrics and contradict them.
    for stale in (TRAJECTORIES_FILE, PREPROCESS_STATE):
        remove_own(out / stale)
    for folder in (FIGURES_DIR, EXPORT_DIR):
        if (out / folder).is_dir() and not (out / folder).is_symlink():
            for made in (out / folder).iterdir():
                if made.suffix in STALE_SUFFIXES and made.is_file() and not made.is_symlink():
                    made.unlink()
    write_text_atomic(out / CONFIG_FILE, yaml.safe_dump(cfg, sort_keys=False))


def write(result: RunResult, out: Path | str | None = None, begun: bool = False) -> None:
    """Write every report file of ``result`` into ``out`` (default ``result.output_dir``),
    ``metrics.json`` last; ``begun``: :func:`begin` was called for ``out`` already (the
    pipeline does, before it trains). A result whose scores are not all finite numbers
    (:func:`unscored`), or whose config's ``objective`` names no number of it, raises before
    ``metrics.json`` is written: such a report would claim what it does not hold.

    Figures (``report.figures``, :func:`figure_mode`) are drawn from ``result`` alone
    (:func:`lfdkit.plotting.draw_all`), with those the run's plugins draw of their own
    (:meth:`lfdkit.plugin.Plugin.draw_figures`)."""
    folder = out if out is not None else result.output_dir
    if folder is None:
        raise ValueError("report.write needs an output dir: give out= or result.output_dir")
    if result.learner is None or result.chain is None:
        raise ValueError("report.write needs a result with its learner and filter chain")
    out = Path(folder)
    if not begun:
        begin(out, result.config)
    bad = unscored(result.metrics)
    if bad:
        shown = ", ".join(f"{key} = {flatten(result.metrics)[key]}" for key in bad[:4])
        raise DataError(
            f"the run's scores are not finite numbers ({shown}); the data's values are too "
            "large or too small to compute with: convert them to another unit"
        )
    if result.objective is None:
        result.objective = objective_value(result.config, result.metrics)
    result.metrics = {"status": COMPLETE, **result.metrics}
    staging = out / ".learner.tmp"
    discard(staging)
    check_target(out / LEARNER_DIR, folder=True)  # before the learner is saved
    result.learner.save(own_folder(staging))
    replace_folder(staging, out / LEARNER_DIR)
    result.chain.save(out / PREPROCESS_STATE)
    save_npz_atomic(out / TRAJECTORIES_FILE, result.trajectories)
    mode = figure_mode(result.config)
    if mode != "none":
        from lfdkit import plotting

        folder = out / FIGURES_DIR
        result.metrics["figures"] = plotting.draw_all(result, folder, only_overview=mode != "all")
    write_json_atomic(out / METRICS_FILE, result.metrics)


def write_incomplete(out: Path, interrupted: RunInterrupted, metrics: dict[str, Any]) -> None:
    """The partial report of a run stopped by Ctrl-C/SIGTERM: ``metrics.json`` with
    ``status: incomplete`` and how to resume (written atomically, like a finished one)."""
    out.mkdir(parents=True, exist_ok=True)
    checkpoint = interrupted.checkpoint
    info: dict[str, Any] = {
        "signal": interrupted.signal_name,
        "message": str(interrupted),
        "checkpoint": None if checkpoint is None else str(checkpoint),
        "resume": None if checkpoint is None else shlex.quote(override("checkpoint.resume", out)),
        "at": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    write_json_atomic(out / METRICS_FILE, {"status": INCOMPLETE, "interrupted": info, **metrics})


def read_metrics(run_dir: Path | str) -> tuple[dict[str, Any] | None, str]:
    """``(metrics, status)`` of ``run_dir``'s ``metrics.json``: status ``complete`` (metrics
    returned), ``incomplete`` (interrupted; metrics returned), ``unfinished`` (no
    metrics.json: running, killed, or failed) or ``damaged`` (not JSON, not a mapping, or
    complete with scores that are not finite numbers)."""
    path = Path(run_dir) / METRICS_FILE
    if not path.exists():
        return None, UNFINISHED
    try:
        metrics = read_json(path)
    except (OSError, ValueError):  # a FIFO or a folder too: never waited on
        return None, DAMAGED
    if not isinstance(metrics, dict):
        return None, DAMAGED
    state = str(metrics.get("status", COMPLETE))
    if state == COMPLETE and unscored(metrics):
        return None, DAMAGED
    return metrics, state


def status(run_dir: Path | str) -> str:
    """The status of ``run_dir``'s report (see :func:`read_metrics`)."""
    return read_metrics(run_dir)[1]


#: Why a run dir of each status is not a finished report.
NOT_FINISHED = {
    INCOMPLETE: "was interrupted",
    UNFINISHED: "has no metrics.json",
    DAMAGED: "has a metrics.json that is truncated, or scores that are not finite numbers",
}


def read(run_dir: Path | str) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``(metrics, trajectories)`` of a finished run directory; :class:`DataError` for a run
    that did not finish (interrupted, killed or failed) or whose report is damaged, and
    :class:`CheckpointError` naming ``trajectories.npz`` when it is missing or damaged."""
    run_dir = Path(run_dir)
    metrics, state = read_metrics(run_dir)
    if metrics is None or state != COMPLETE:
        raise DataError(f"{run_dir} {NOT_FINISHED.get(state, state)}: not a finished report")
    trajectories = read_npz(
        run_dir / TRAJECTORIES_FILE,
        "trajectories file",
        "the run dir is incomplete (copy the whole folder)",
        "re-run the run that wrote it",
    )
    return metrics, trajectories
