"""Multirun bookkeeping that holds whichever Hydra launcher ran the jobs.

Launchers (basic, joblib, submitit, ray) run jobs in other processes or on other machines, so
nothing a job leaves in memory reaches the process that started the sweep: what each job
leaves in its own output dir is the only shared record. A job that stopped on an
:class:`~lfdkit.errors.LfdError` leaves ``error.txt`` there (see :func:`lfdkit.cli.run_job`),
a finished one ``metrics.json``.

A sweep dir belongs to one multirun: :class:`FailedJobsCallback` creates
``<sweep dir>/.lfdkit.sweep.json`` exclusively when the multirun starts (its id, process and
the jobs it plans), and a second multirun given the same ``hydra.sweep.dir`` stops there with
exit code 2. Each job that ran writes the sweep's id into its folder (``.lfdkit.job.json``), so
a folder whose report another run wrote does not count as this multirun's result.

:class:`FailedJobsCallback` reads those files when the multirun ends and, if any job failed,
ends the process with exit code 2 and one ``lfdkit: error:`` line naming the failed jobs. It
is selected by ``conf/hydra/callbacks/lfdkit.yaml`` (``hydra/callbacks=lfdkit``, the default);
Hydra calls ``on_multirun_end`` callbacks in reverse order of their config, so an
experiment's own callbacks (the summary) still run first.
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
import secrets
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback

from lfdkit.atomic import own_folder, write_text
from lfdkit.errors import ConfigError, DataError, LfdError
from lfdkit.reading import read_json, read_yaml
from lfdkit.rundir import HYDRA_DIR

log = logging.getLogger(__name__)
#: The config of the multirun this process drives, between its start and its end.
_RUNNING: Any = None


def job_overrides(folder: Path) -> list[str]:
    """The overrides of the job in ``folder`` (``["a=1", "b=x"]``), from ``.hydra`` (none
    when that file is missing or damaged)."""
    overrides_file = folder / HYDRA_DIR / "overrides.yaml"
    if not overrides_file.exists():
        return []
    try:
        overrides = read_yaml(overrides_file)
    except (OSError, ValueError):
        return []
    return [str(o) for o in overrides] if isinstance(overrides, list) else []


def drop_shared(overrides: dict[str, list[str]]) -> dict[str, list[str]]:
    """Each job's overrides that not every job shares, by job (all of them for one job)."""
    if len(overrides) < 2:
        return overrides
    shared = set.intersection(*(set(o) for o in overrides.values()))
    return {name: [o for o in found if o not in shared] for name, found in overrides.items()}


def varying_overrides(folders: list[Path]) -> dict[str, list[str]]:
    """Each job folder's overrides that not every job of ``folders`` shares, by folder name."""
    return drop_shared({folder.name: job_overrides(folder) for folder in folders})


#: The owner of a sweep dir: ``{"id", "pid", "host", "started", "jobs"}``.
SWEEP_FILE = ".lfdkit.sweep.json"
#: Left in a job's folder by the job that ran there: ``{"sweep": the owner's id}``.
JOB_STAMP = ".lfdkit.job.json"


def planned_jobs(config: Any) -> list[list[str]] | None:
    """The overrides of every job the basic sweeper will launch for ``config`` (the
    multirun's), in job-number order; ``None`` for other sweepers (Optuna decides as it goes)
    or sweeps it cannot expand."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException
    from omegaconf import OmegaConf

    sweeper = OmegaConf.to_container(config.hydra.sweeper, resolve=False)
    if not isinstance(sweeper, dict) or not str(sweeper.get("_target_", "")).endswith(
        "BasicSweeper"
    ):
        return None
    params = [f"{k}={v}" for k, v in (sweeper.get("params") or {}).items()]
    try:
        parsed = OverridesParser.create().parse_overrides([*params, *config.hydra.overrides.task])
        (batch,) = BasicSweeper.split_arguments(parsed, None)
    except (HydraException, ValueError):
        return None
    return [list(job) for job in batch]


#: Sweep dirs this process owns, with the descriptor of their owner file holding its ``flock``.
_OWNED: dict[Path, int] = {}


def claim_sweep(config: Any) -> None:
    """Make the multirun of ``config`` the owner of its sweep dir; :class:`ConfigError` if
    another multirun owns it (alive, or ended), or it already holds job folders of a multirun
    that left no owner file.

    The owner file holds an ``flock`` for as long as its multirun runs; the kernel drops it
    when the multirun dies, so a multirun killed before it ended (Ctrl-C, SIGKILL, a lost
    node) does not hold its sweep dir: a retry into it takes it over and runs its jobs again.
    One that ended (:func:`end_sweep`) keeps it."""
    sweep_dir = Path(str(config.hydra.sweep.dir))
    own_folder(sweep_dir)
    owner = {
        "id": secrets.token_hex(8),
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "jobs": planned_jobs(config),
    }
    path = sweep_dir / SWEEP_FILE
    fd = None if sweep_dir.resolve() in _OWNED else _create_owner(path, owner)
    if fd is None:
        fd = _take_over(path, owner)
    else:
        earlier = [p.name for p in sweep_dir.iterdir() if (p / HYDRA_DIR).is_dir()]
        if earlier:
            os.close(fd)
            path.unlink()
            raise ConfigError(
                f"{sweep_dir} already holds the job folders {sorted(earlier)[:5]} of an earlier "
                f"multirun; {SWEEP_HINT}"
            )
    _OWNED[sweep_dir.resolve()] = fd


SWEEP_HINT = "give this multirun its own hydra.sweep.dir (or delete that folder)"


def _create_owner(path: Path, owner: dict[str, Any]) -> int | None:
    """A descriptor of the new owner file ``path`` holding ``owner`` and its ``flock``
    (written and locked under a temporary name, then linked: no one sees it unlocked);
    ``None`` when ``path`` exists."""
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    tmp.unlink(missing_ok=True)
    fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_RDWR | os.O_NOFOLLOW, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.write(fd, json.dumps(owner).encode())
        os.link(tmp, path, follow_symlinks=False)
    except FileExistsError:
        os.close(fd)
        return None
    finally:
        tmp.unlink(missing_ok=True)
    return fd


def _take_over(path: Path, owner: dict[str, Any]) -> int:
    """A descriptor of the existing owner file ``path`` rewritten for ``owner``, when its
    multirun died before it ended; :class:`ConfigError` naming it otherwise."""
    sweep_dir = path.parent
    try:
        fd = os.open(path, os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError as err:
        raise ConfigError(f"{path} cannot be opened ({err.strerror or err}); {SWEEP_HINT}") from err
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        alive = sweep_owner(sweep_dir) or {}
        os.close(fd)
        raise ConfigError(
            f"{sweep_dir} belongs to another multirun (pid {alive.get('pid')} on "
            f"{alive.get('host')}, started {alive.get('started')}, still running); {SWEEP_HINT}"
        ) from None
    other, problem = read_owner(sweep_dir)
    if other is None or other.get("ended"):
        os.close(fd)
        why = problem or f"it ended at {other.get('ended') if other else None}"
        raise ConfigError(
            f"{sweep_dir} belongs to another multirun (pid {(other or {}).get('pid')} on "
            f"{(other or {}).get('host')}, started {(other or {}).get('started')}; {why}); "
            f"{SWEEP_HINT}"
        )
    log.warning(
        "taking over %s from the multirun of pid %s on %s, which died before it ended; its "
        "jobs run again",
        sweep_dir,
        other.get("pid"),
        other.get("host"),
    )
    os.ftruncate(fd, 0)
    os.pwrite(fd, json.dumps(owner).encode(), 0)
    return fd


def end_sweep(sweep_dir: Path) -> None:
    """Record in the owner file of ``sweep_dir`` (owned by this process) that its multirun
    ended, and release it: a later multirun given this sweep dir is refused."""
    fd = _OWNED.pop(sweep_dir.resolve(), None)
    if fd is None:
        return
    owner = json.loads(os.pread(fd, 1 << 20, 0) or b"{}")
    owner["ended"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    os.ftruncate(fd, 0)
    os.pwrite(fd, json.dumps(owner).encode(), 0)
    os.close(fd)


def read_owner(sweep_dir: Path) -> tuple[dict[str, Any] | None, str | None]:
    """``(owner, problem)``: what :func:`claim_sweep` wrote in ``sweep_dir`` (``None`` when
    there is no owner file), and why the file is damaged (``None``: it is not)."""
    path = sweep_dir / SWEEP_FILE
    if not path.exists() and not path.is_symlink():
        return None, None
    try:
        owner = read_json(path)
    except (OSError, ValueError) as err:
        return None, f"its owner file {path} cannot be read ({err})"
    jobs = owner.get("jobs") if isinstance(owner, dict) else None
    if (
        not isinstance(owner, dict)
        or not isinstance(owner.get("id"), str)
        or not (jobs is None or isinstance(jobs, list))
        or not all(isinstance(job, list) for job in jobs or [])
    ):
        return None, f"its owner file {path} is damaged (not the id and plan lfdkit writes)"
    return owner, None


def sweep_owner(sweep_dir: Path) -> dict[str, Any] | None:
    """What :func:`claim_sweep` wrote in ``sweep_dir`` (``None``: nothing readable)."""
    return read_owner(sweep_dir)[0]


def stamp_job(sweep_dir: Path, job_dir: Path, number: int | None = None) -> None:
    """Record in ``job_dir`` that the multirun owning ``sweep_dir`` ran its job ``number``
    there (the number finds the job in the plan when ``hydra.sweep.subdir`` names the folder
    otherwise than by it)."""
    owner = sweep_owner(sweep_dir)
    if owner is not None:
        write_text(job_dir / JOB_STAMP, json.dumps({"sweep": owner.get("id"), "job": number}))


def job_number(folder: Path) -> str:
    """The number of the multirun job that ran in ``folder``: from its stamp
    (:func:`stamp_job`), else the folder's name (Hydra's default ``hydra.sweep.subdir``)."""
    try:
        stamp = read_json(folder / JOB_STAMP)
    except (OSError, ValueError):
        stamp = None
    number = stamp.get("job") if isinstance(stamp, dict) else None
    return str(number) if isinstance(number, int) and not isinstance(number, bool) else folder.name


def foreign_jobs(sweep_dir: Path, folders: list[Path]) -> list[Path]:
    """The job ``folders`` the multirun owning ``sweep_dir`` did not run itself (a job that
    was refused, or a report another run wrote there)."""
    owner = sweep_owner(sweep_dir)
    if owner is None:
        return []
    foreign = []
    for folder in folders:
        try:
            stamp = read_json(folder / JOB_STAMP)
        except (OSError, ValueError):
            stamp = None
        if not isinstance(stamp, dict) or stamp.get("sweep") != owner.get("id"):
            foreign.append(folder)
    return foreign


def failure_message(sweep_dir: Path) -> str | None:
    """One line naming every failed job under ``sweep_dir``; None when all finished.

    A job failed when it left ``error.txt`` or no ``metrics.json``. Each job is named by its
    folder and the overrides that differ between the jobs; the first error is quoted (each
    failed job's own is in its ``error.txt``).
    """
    from lfdkit.experiments.summary import load_jobs, missing_jobs

    jobs = load_jobs(sweep_dir)
    _, damaged = read_owner(sweep_dir)
    for folder in foreign_jobs(sweep_dir, [job.folder for job in jobs]):
        job = next(job for job in jobs if job.folder == folder)
        job.metrics = None
        job.error = job.error or (
            "did not run in its folder (another run held it); the report there is not this "
            "multirun's"
        )
    failed = [job for job in jobs if job.error is not None]
    missing = missing_jobs(sweep_dir, jobs)
    if damaged:
        plan = (
            f"the multirun in {sweep_dir} cannot be checked: {damaged}, so which jobs it planned "
            "and ran is unknown"
        )
        bad = f"; {len(failed)} of its {len(jobs)} job folders failed" if failed else ""
        return f"{plan}{bad}"
    if not failed and not missing:
        return None
    overrides = drop_shared({job.folder.name: job_overrides(job.folder) for job in jobs} | missing)
    named = [(job.folder.name, job.error) for job in failed]
    named += [(number, "never started") for number in missing]
    names = ", ".join(f"{number} ({' '.join(overrides[number])})" for number, _ in named)
    return (
        f"{len(named)} of {len(overrides)} jobs in {sweep_dir} failed: {names}; "
        f"job {named[0][0]}: {named[0][1]}"
    )


class FailedJobsCallback(Callback):
    """Own the sweep dir (:func:`claim_sweep`) and end a multirun with exit code 2 when a job
    failed, did not run in its folder or never started, naming each.

    A multirun whose sweep dir holds no job folders at all also ends with code 2: its jobs
    wrote their reports somewhere else (workers with another working directory and a
    relative ``hydra.sweep.dir``).
    """

    def on_multirun_start(self, config: Any, **kwargs: Any) -> None:
        from lfdkit.console import escape_logs, fail
        from lfdkit.experiments.checks import check_multirun

        escape_logs()
        global _RUNNING
        try:
            check_multirun(config)
            claim_sweep(config)
        except LfdError as err:
            sys.exit(fail(str(err)))
        _RUNNING = config

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        from lfdkit.console import fail

        global _RUNNING
        _RUNNING = None
        sweep_dir = Path(str(config.hydra.sweep.dir))
        end_sweep(sweep_dir)
        try:
            message = failure_message(sweep_dir)
        except DataError as err:
            message = (
                f"the jobs' output dirs are not where this process looks: {err}. A launcher "
                "whose workers run in another working directory (a Ray cluster started "
                "elsewhere) needs an absolute hydra.sweep.dir on a filesystem they share"
            )
        if message is not None:
            sys.exit(fail(message))


@contextmanager
def sweep_failures_reported() -> Iterator[None]:
    """Inside the block (the ``lfdkit`` command running Hydra), a multirun whose sweeper or
    launcher raises after it started (Optuna when no trial completed, a launcher that lost
    its workers) still ends as any multirun does: its sweep dir is released as ended, the
    summary of what ran is written, and the process ends with one ``lfdkit: error:`` line and
    exit code 2, not Hydra's traceback and 1."""
    from hydra._internal.hydra import Hydra

    original = Hydra.multirun

    def multirun(self: Hydra, *args: Any, **kwargs: Any) -> Any:
        try:
            return original(self, *args, **kwargs)
        except Exception as err:
            if _RUNNING is None:  # before the multirun started: Hydra's own error
                raise
            _end_broken_sweep(_RUNNING, err)

    Hydra.multirun = multirun  # type: ignore[method-assign]
    try:
        yield
    finally:
        Hydra.multirun = original  # type: ignore[method-assign]


def _end_broken_sweep(config: Any, err: Exception) -> None:
    """End the multirun of ``config``, whose sweeper or launcher raised ``err``."""
    from lfdkit.console import fail
    from lfdkit.experiments.summary import write_summary

    global _RUNNING
    _RUNNING = None
    sweep_dir = Path(str(config.hydra.sweep.dir))
    end_sweep(sweep_dir)
    log.debug("the sweeper or launcher of %s raised", sweep_dir, exc_info=err)
    try:
        write_summary(sweep_dir)
        jobs = failure_message(sweep_dir)
    except DataError:  # no job folder: none ran
        jobs = "no job ran"
    except LfdError as summary_error:
        jobs = str(summary_error)
    detail = " ".join(f"{type(err).__name__}: {err}".split())
    sys.exit(
        fail(
            f"the multirun in {sweep_dir} stopped: its sweeper or launcher raised {detail}"
            + (f"; {jobs}" if jobs else "")
        )
    )
