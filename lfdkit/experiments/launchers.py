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

import json
import os
import secrets
import socket
import sys
import time
from pathlib import Path
from typing import Any

import yaml
from hydra.experimental.callback import Callback

from lfdkit.atomic import write_text
from lfdkit.errors import ConfigError, DataError
from lfdkit.rundir import HYDRA_DIR


def job_overrides(folder: Path) -> list[str]:
    """The overrides of the job in ``folder`` (``["a=1", "b=x"]``), from ``.hydra``."""
    overrides_file = folder / HYDRA_DIR / "overrides.yaml"
    if not overrides_file.is_file():
        return []
    return [str(o) for o in yaml.safe_load(overrides_file.read_text()) or []]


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


def claim_sweep(config: Any) -> None:
    """Make the multirun of ``config`` the owner of its sweep dir; :class:`ConfigError` if
    another multirun owns it, or it already holds job folders."""
    sweep_dir = Path(str(config.hydra.sweep.dir))
    sweep_dir.mkdir(parents=True, exist_ok=True)
    owner = {
        "id": secrets.token_hex(8),
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "jobs": planned_jobs(config),
    }
    hint = "give this multirun its own hydra.sweep.dir (or delete that folder)"
    try:
        fd = os.open(sweep_dir / SWEEP_FILE, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        other = sweep_owner(sweep_dir) or {}
        raise ConfigError(
            f"{sweep_dir} belongs to another multirun (pid {other.get('pid')} on "
            f"{other.get('host')}, started {other.get('started')}); {hint}"
        ) from None
    with os.fdopen(fd, "w") as handle:
        json.dump(owner, handle)
    earlier = [p.name for p in sweep_dir.iterdir() if (p / ".hydra").is_dir()]
    if earlier:
        (sweep_dir / SWEEP_FILE).unlink()
        raise ConfigError(
            f"{sweep_dir} already holds the job folders {sorted(earlier)[:5]} of an earlier "
            f"multirun; {hint}"
        )


def sweep_owner(sweep_dir: Path) -> dict[str, Any] | None:
    """What :func:`claim_sweep` wrote in ``sweep_dir`` (``None``: nothing readable)."""
    try:
        owner = json.loads((sweep_dir / SWEEP_FILE).read_text())
    except (OSError, ValueError):
        return None
    return owner if isinstance(owner, dict) else None


def stamp_job(sweep_dir: Path, job_dir: Path) -> None:
    """Record in ``job_dir`` that the multirun owning ``sweep_dir`` ran this job there."""
    owner = sweep_owner(sweep_dir)
    if owner is not None:
        write_text(job_dir / JOB_STAMP, json.dumps({"sweep": owner.get("id")}))


def foreign_jobs(sweep_dir: Path, folders: list[Path]) -> list[Path]:
    """The job ``folders`` the multirun owning ``sweep_dir`` did not run itself (a job that
    was refused, or a report another run wrote there)."""
    owner = sweep_owner(sweep_dir)
    if owner is None:
        return []
    foreign = []
    for folder in folders:
        try:
            stamp = json.loads((folder / JOB_STAMP).read_text())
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
    for folder in foreign_jobs(sweep_dir, [job.folder for job in jobs]):
        job = next(job for job in jobs if job.folder == folder)
        job.metrics = None
        job.error = job.error or (
            "did not run in its folder (another run held it); the report there is not this "
            "multirun's"
        )
    failed = [job for job in jobs if job.error is not None]
    missing = missing_jobs(sweep_dir, jobs)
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
        from lfdkit.cli import fail

        try:
            claim_sweep(config)
        except ConfigError as err:
            sys.exit(fail(str(err)))

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        from lfdkit.cli import fail

        sweep_dir = Path(str(config.hydra.sweep.dir))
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
