"""Multirun bookkeeping that holds whichever Hydra launcher ran the jobs.

Launchers (basic, joblib, submitit, ray) run jobs in other processes or on other machines, so
nothing a job leaves in memory reaches the process that started the sweep: what each job
leaves in its own output dir is the only shared record. A job that stopped on an
:class:`~lfdkit.errors.LfdError` leaves ``error.txt`` there (see :func:`lfdkit.cli.run_job`),
a finished one ``metrics.json``.

:class:`FailedJobsCallback` reads those files when the multirun ends and, if any job failed,
ends the process with exit code 2 and one ``lfdkit: error:`` line naming the failed jobs. It
is selected by ``conf/hydra/callbacks/lfdkit.yaml`` (``hydra/callbacks=lfdkit``, the default);
Hydra calls ``on_multirun_end`` callbacks in reverse order of their config, so an
experiment's own callbacks (the summary) still run first.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import yaml
from hydra.experimental.callback import Callback

from lfdkit.errors import DataError


def job_overrides(folder: Path) -> list[str]:
    """The overrides of the job in ``folder`` (``["a=1", "b=x"]``), from ``.hydra``."""
    overrides_file = folder / ".hydra" / "overrides.yaml"
    if not overrides_file.is_file():
        return []
    return [str(o) for o in yaml.safe_load(overrides_file.read_text()) or []]


def varying_overrides(folders: list[Path]) -> dict[str, list[str]]:
    """Each job folder's overrides that not every job of ``folders`` shares, by folder name
    (all of them when there is one job)."""
    overrides = {folder.name: job_overrides(folder) for folder in folders}
    if len(overrides) < 2:
        return overrides
    shared = set.intersection(*(set(o) for o in overrides.values()))
    return {name: [o for o in found if o not in shared] for name, found in overrides.items()}


def failure_message(sweep_dir: Path) -> str | None:
    """One line naming every failed job under ``sweep_dir``; None when all finished.

    A job failed when it left ``error.txt`` or no ``metrics.json``. Each job is named by its
    folder and the overrides that differ between the jobs; the first error is quoted (each
    failed job's own is in its ``error.txt``).
    """
    from lfdkit.experiments.summary import load_jobs

    jobs = load_jobs(sweep_dir)
    failed = [job for job in jobs if job.error is not None]
    if not failed:
        return None
    overrides = varying_overrides([job.folder for job in jobs])
    names = ", ".join(
        f"{job.folder.name} ({' '.join(overrides[job.folder.name])})" for job in failed
    )
    return (
        f"{len(failed)} of {len(jobs)} jobs in {sweep_dir} failed: {names}; "
        f"job {failed[0].folder.name}: {failed[0].error}"
    )


class FailedJobsCallback(Callback):
    """End a multirun with exit code 2 when a job failed, naming each failed job.

    A multirun whose sweep dir holds no job folders at all also ends with code 2: its jobs
    wrote their reports somewhere else (workers with another working directory and a
    relative ``hydra.sweep.dir``).
    """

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
