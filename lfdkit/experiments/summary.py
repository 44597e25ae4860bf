"""One summary per multirun: a table with methods as rows, a CSV and a figure grid.

A multirun directory holds one folder per job (Hydra's ``<sweep dir>/<job number>``), each with
``.hydra/config.yaml`` and, when the job finished, the report's ``metrics.json`` and
``trajectories.npz`` (a failed job leaves ``error.txt``). The experiment's config says how to
summarise in a ``summary`` node::

    summary:
      title: Table 1 ...
      rows: learner.name            # config key(s) naming the method of a job: one row each
                                    # (choices.<group>: the option Hydra chose, e.g. a preset)
      order: [gan, dmp, promp, gmr, mean]
      columns: preprocess.filters.noise.sigma   # optional key splitting every metric column
      metrics: {MSE: reproduction.mse, Generation (ms): generation_ms}   # label -> metric
      panels: [dataset.shape]       # figure grid: one row per value combination
      ranks: true                   # optional: a second table ranking the methods per column
      values: {robot.predict_goal: {false: (current goal)}}   # optional: row value labels
      layout: long                  # optional: a row per method and column value instead
      notes: ["Generation: ..."]    # optional: lines printed under the table

Every cell is the mean over the jobs sharing that method (and column value): the shapes,
tasks and seeds of the sweep. Written next to the job folders:

* ``summary.md``: the table (means), the jobs it averages and any failed jobs;
* ``summary.csv``: the same table with the standard deviation and count of every cell;
* ``jobs.csv``: one line per job with its swept values and metrics;
* ``summary_grid.png``: one panel per method and ``panels`` combination: demonstrations
  (grey), learned (red), each job's generalised trajectory (dashed, a colour per task when a
  panel holds several, with the task's start and goal marked) and, for robot runs, the
  executed path (purple) and the goal it followed (green: moving in an online run).

A multirun whose config has no ``summary`` node (``lfdkit -m dataset.shape=A,G,X``) gets one
row per job, labelled by its overrides, with the main metrics (:data:`MAIN_METRICS`).

``lfdkit summary DIR`` rebuilds them from an existing multirun directory; the Hydra callback
:class:`SummaryCallback` writes them when any multirun ends.
"""

from __future__ import annotations

import argparse
import csv
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from hydra.experimental.callback import Callback

from lfdkit import report
from lfdkit.archive import NUMPY_READ_ERRORS, load_npz
from lfdkit.atomic import atomic_path, write_text
from lfdkit.errors import DataError, LfdError, printable
from lfdkit.experiments.launchers import job_overrides, read_owner, varying_overrides
from lfdkit.reading import read_text, read_yaml
from lfdkit.rundir import CONFIG_FILE, ERROR_FILE, HYDRA_DIR, METRICS_FILE, TRAJECTORIES_FILE

log = logging.getLogger(__name__)

SUMMARY_FILES = ("summary.md", "summary.csv", "jobs.csv", "summary_grid.png")


@dataclass
class Job:
    """One job of the multirun: its folder, config, metrics (None if it failed) and error."""

    folder: Path
    config: dict[str, Any]
    metrics: dict[str, Any] | None
    error: str | None


def lookup(node: Any, dotted: str) -> Any:
    """``node["a"]["b"]`` for ``"a.b"``; None when a key is missing."""
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return node


def show(value: Any) -> str:
    """A config value as a table label: ``0.0``, ``Sshape``, ``[-120, 100]``."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(show(v) for v in value) + "]"
    return str(value)


#: ``rows`` of the summary of a multirun without a ``summary`` node: one row per job.
BY_JOB = "overrides"
#: Metrics of that summary (label -> metric), those that some job reports.
MAIN_METRICS = {
    "MSE": "reproduction.mse",
    "DTW": "reproduction.dtw",
    "DCA": "reproduction.dca",
    "Generation (ms)": "generation_ms",
    "Fit (s)": "fit_seconds",
    "Generalisation DCA": "generalisation.dca",
    "Generalisation Procrustes": "generalisation.procrustes",
    "Robot DCA": "robot.demo_dca",
    "Tracking RMS (mm)": "robot.tracking_rms_mm",
}


def method_of(job: Job, spec: dict[str, Any]) -> str:
    """The row label of ``job``: the values of the ``rows`` key(s) that are set, joined (or,
    for :data:`BY_JOB`, the job's own overrides)."""
    if spec["rows"] == BY_JOB:
        return " ".join(spec["labels"].get(job.folder.name, [])) or f"job {job.folder.name}"
    keys = spec["rows"] if isinstance(spec["rows"], list) else [spec["rows"]]
    names = spec.get("values") or {}
    shown = []
    for key in keys:
        value = lookup(job.config, key)
        if value is not None:
            labels = {show(k): str(v) for k, v in (names.get(key) or {}).items()}
            shown.append(labels.get(show(value), show(value)))
    return " ".join(shown)


def _choices(folder: Path) -> dict[str, Any]:
    """The config options Hydra chose for the job in ``folder`` (``learner: gan_paper``), from
    its ``.hydra/hydra.yaml``; empty when that is missing or unreadable. A summary's ``rows``
    may name them as ``choices.<group>``: a preset of a plugin has the plugin's ``name``."""
    try:
        hydra = read_yaml(folder / HYDRA_DIR / "hydra.yaml")
        choices = hydra["hydra"]["runtime"]["choices"]
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    return dict(choices) if isinstance(choices, dict) else {}


def load_jobs(sweep_dir: Path) -> list[Job]:
    """The jobs under ``sweep_dir``, in job-number order."""
    if not sweep_dir.is_dir():
        raise DataError(f"{sweep_dir} is not a directory; give a multirun directory")
    run_files = [
        name for name in (HYDRA_DIR, CONFIG_FILE, METRICS_FILE) if (sweep_dir / name).exists()
    ]
    if run_files:
        raise DataError(
            f"{sweep_dir} is the directory of a single run (it holds {', '.join(run_files)}), "
            "not of a multirun; give the multirun's directory, which holds one folder per job "
            "(outputs/multirun/...)"
        )
    jobs = []
    for folder in sorted(sweep_dir.iterdir(), key=lambda p: (len(p.name), p.name)):
        config_file = folder / HYDRA_DIR / CONFIG_FILE
        if not config_file.is_file():
            config_file = folder / CONFIG_FILE
        if folder.name.startswith(".") or not folder.is_dir() or not config_file.is_file():
            continue
        try:
            config = read_yaml(config_file) or {}
        except (OSError, ValueError) as err:
            raise DataError(f"{config_file} cannot be read ({err}); is the sweep damaged?") from err
        if not isinstance(config, dict):
            raise DataError(f"{config_file} holds no config mapping; is the sweep damaged?")
        config.setdefault("choices", _choices(folder))
        error_file = folder / ERROR_FILE
        metrics, state = report.read_metrics(folder)
        error = _error_of(error_file)
        if metrics is not None and state == report.INCOMPLETE:
            interrupted = metrics.get("interrupted") or {}
            error = f"interrupted by {interrupted.get('signal')}: {interrupted.get('message')}"
            metrics = None  # a partial report is not a result
        if metrics is None and error is None:
            error = f"metrics.json: {report.NOT_FINISHED[state]} (the job did not finish)"
        jobs.append(Job(folder, config, metrics, error))
    if not jobs:
        raise DataError(
            f"{sweep_dir} holds no job folders (<job>/.hydra/config.yaml); "
            "give the directory of a multirun (outputs/multirun/...)"
        )
    return jobs


def _error_of(error_file: Path) -> str | None:
    """The one line a failed job left in ``error_file`` (``None``: it left none)."""
    if not error_file.exists():
        return None
    try:
        return read_text(error_file).strip() or "error.txt is empty"
    except (OSError, ValueError) as err:
        return f"its error.txt cannot be read ({err})"


def missing_jobs(sweep_dir: Path, jobs: Sequence[Job]) -> dict[str, list[str]]:
    """``{job number: its overrides}`` of the jobs the multirun planned in ``sweep_dir``
    (:func:`lfdkit.experiments.launchers.planned_jobs`) that left no folder: never started."""
    from lfdkit.experiments.launchers import job_number, sweep_owner

    planned = (sweep_owner(sweep_dir) or {}).get("jobs") or []
    present = {job_number(job.folder) for job in jobs}
    return {str(n): list(o) for n, o in enumerate(planned) if str(n) not in present}


def summary_spec(jobs: Sequence[Job]) -> dict[str, Any]:
    """The experiment's ``summary`` node (from the first job's config); without one, a row per
    job (its overrides) and the :data:`MAIN_METRICS` that some job reports."""
    spec = jobs[0].config.get("summary")
    if spec is None:
        reported = {
            label: key
            for label, key in MAIN_METRICS.items()
            if any(isinstance(lookup(j.metrics, key), (int, float)) for j in jobs if j.metrics)
        }
        return {
            "title": "Multirun summary",
            "rows": BY_JOB,
            "labels": varying_overrides([j.folder for j in jobs]),
            "metrics": reported or MAIN_METRICS,
        }
    if not isinstance(spec, dict) or "rows" not in spec or "metrics" not in spec:
        raise DataError(
            f"the jobs in {jobs[0].folder.parent} have a 'summary' node without 'rows' and "
            "'metrics' in their config; see lfdkit/experiments/summary.py"
        )
    return spec


def _ordered(values: Sequence[str], order: Sequence[str]) -> list[str]:
    distinct = list(dict.fromkeys(values))
    known = [v for v in order if v in distinct]
    return known + [v for v in distinct if v not in known]


@dataclass
class Table:
    """Aggregated cells: ``cells[(method, column label)] = (mean, std, count)``."""

    methods: list[str]
    columns: list[str]
    cells: dict[tuple[str, str], tuple[float, float, int]]


def _column_label(metric: str, split_key: str | None, value: str | None) -> str:
    if split_key is None:
        return metric
    return f"{metric} ({split_key.rsplit('.', 1)[-1]}={value})"


def _split_values(jobs: Sequence[Job], split_key: str | None) -> list[str | None]:
    """The values of the ``columns`` key over ``jobs``, in order (``[None]`` without one)."""
    if not split_key:
        return [None]
    return list(dict.fromkeys(show(lookup(j.config, split_key)) for j in jobs))


def aggregate(jobs: Sequence[Job], spec: dict[str, Any]) -> Table:
    """Mean, standard deviation and count of every metric per method and column value."""
    split_key = spec.get("columns")
    done = [j for j in jobs if j.metrics is not None]
    methods = _ordered([method_of(j, spec) for j in jobs], spec.get("order", []))
    split_values = _split_values(jobs, split_key)
    columns, cells = [], {}
    for metric, metric_key in spec["metrics"].items():
        for value in split_values:
            label = _column_label(metric, split_key, value)
            columns.append(label)
            for method in methods:
                numbers = [
                    float(lookup(j.metrics, metric_key))
                    for j in done
                    if method_of(j, spec) == method
                    and (split_key is None or show(lookup(j.config, split_key)) == value)
                    and isinstance(lookup(j.metrics, metric_key), (int, float))
                ]
                if numbers:
                    cells[(method, label)] = (
                        float(np.mean(numbers)),
                        float(np.std(numbers)),
                        len(numbers),
                    )
    return Table(methods, columns, cells)


def _number(value: float) -> str:
    if not math.isfinite(value):
        return str(value)
    return f"{value:.4g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.2e}"


def markdown(table: Table, jobs: Sequence[Job], spec: dict[str, Any]) -> str:
    """The summary table (means) with what it averages over and any failed jobs."""
    lines = [f"# {spec.get('title', 'Experiment summary')}", ""]
    by_job = spec["rows"] == BY_JOB
    split_key = spec.get("columns")
    if spec.get("layout") == "long" and split_key and not by_job:
        lines += _long_rows(table, jobs, spec, split_key)
    else:
        status = ["Status"] if by_job else []
        header = ["Job" if by_job else "Method", *status, *table.columns]
        lines.append("| " + " | ".join(header) + " |")
        lines.append("|---|" + "---|" * (len(status) + len(table.columns)))
        for method in table.methods:
            cells = [table.cells.get((method, c)) for c in table.columns]
            shown = [_number(cell[0]) if cell else "n/a" for cell in cells]
            if by_job:
                ok = any(j.metrics is not None for j in jobs if method_of(j, spec) == method)
                shown.insert(0, "ok" if ok else "failed")
            lines.append(f"| {method} | " + " | ".join(shown) + " |")
    lines.append("")
    notes = spec.get("notes") or []
    lines += [str(note) for note in ([notes] if isinstance(notes, str) else notes)]
    if notes:
        lines.append("")
    if spec.get("ranks"):
        lines += ranks_table(table)
    finished = [j for j in jobs if j.metrics is not None]
    for key in spec.get("panels", []):
        if key != spec.get("columns"):
            swept = list(dict.fromkeys(show(lookup(j.config, key)) for j in finished))
            lost = [
                v
                for v in dict.fromkeys(show(lookup(j.config, key)) for j in jobs)
                if v not in swept
            ]
            line = f"Mean over {key} in {{{', '.join(swept)}}}."
            if lost:
                line += f" No job with {key} = {', '.join(lost)} finished."
            lines.append(line)
    failed = [j for j in jobs if j.metrics is None]
    missing = missing_jobs(jobs[0].folder.parent, jobs)
    _, damaged = read_owner(jobs[0].folder.parent)
    if damaged:  # the plan is lost: how many jobs there should be is unknown
        lines.append(
            f"{len(jobs) - len(failed)} of the {len(jobs)} job folders finished; the multirun's "
            f"plan is lost ({damaged}): jobs that never started cannot be listed."
        )
    else:
        lines.append(f"{len(jobs) - len(failed)} of {len(jobs) + len(missing)} jobs finished.")
    for job in failed:
        settings = " ".join(job_overrides(job.folder))
        named = f"{job.folder.name} ({settings})" if settings else job.folder.name
        lines.append(f"- job {named} failed: {job.error}")
    for number, overrides in missing.items():
        lines.append(f"- job {number} ({' '.join(overrides)}) never started")
    return "\n".join(printable(line) for line in lines) + "\n"


def _long_rows(
    table: Table, jobs: Sequence[Job], spec: dict[str, Any], split_key: str
) -> list[str]:
    """The table with a row per method and ``columns`` value and a column per metric
    (``layout: long``): narrow where many values times many metrics would be too wide."""
    values = _split_values(jobs, split_key)
    metrics = list(spec["metrics"])
    short = split_key.rsplit(".", 1)[-1]
    lines = ["| Method | " + " | ".join([short, *metrics]) + " |"]
    lines.append("|---|" + "---|" * (len(metrics) + 1))
    for method in table.methods:
        for value in values:
            cells = [table.cells.get((method, _column_label(m, split_key, value))) for m in metrics]
            if not any(cells):
                continue
            shown = [_number(cell[0]) if cell else "n/a" for cell in cells]
            lines.append(f"| {method} | {value} | " + " | ".join(shown) + " |")
    return lines


def ranks_table(table: Table) -> list[str]:
    """Markdown lines ranking the methods in every column of ``table`` (1: the lowest mean;
    methods without a value in a column are left out of its ranking)."""
    lines = ["Ranks (1: lowest, i.e. best, mean):", ""]
    lines.append("| Method | " + " | ".join(table.columns) + " | Mean rank |")
    lines.append("|---|" + "---|" * (len(table.columns) + 1))
    ranks: dict[str, list[int]] = {method: [] for method in table.methods}
    per_column = []
    for column in table.columns:
        scored = sorted(
            (cell[0], method)
            for method in table.methods
            if (cell := table.cells.get((method, column))) is not None
        )
        order = {method: rank for rank, (_, method) in enumerate(scored, start=1)}
        per_column.append(order)
        for method, rank in order.items():
            ranks[method].append(rank)
    for method in table.methods:
        shown = [str(order.get(method, "n/a")) for order in per_column]
        mean = f"{np.mean(ranks[method]):.2f}" if ranks[method] else "n/a"
        lines.append(f"| {method} | " + " | ".join(shown) + f" | {mean} |")
    return [*lines, ""]


def write_tables(table: Table, jobs: Sequence[Job], spec: dict[str, Any], out: Path) -> None:
    """``summary.csv`` (mean, std, n per cell) and ``jobs.csv`` (one line per job)."""
    with atomic_path(out / "summary.csv") as tmp, tmp.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(
            ["method", *[f"{c} {part}" for c in table.columns for part in ("mean", "std", "n")]]
        )
        for method in table.methods:
            row: list[Any] = [method]
            for column in table.columns:
                row += list(table.cells.get((method, column), ("", "", 0)))
            writer.writerow(row)
    keys = list(dict.fromkeys([*filter(None, [spec.get("columns")]), *spec.get("panels", [])]))
    with atomic_path(out / "jobs.csv") as tmp, tmp.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["job", "status", "method", *keys, *spec["metrics"]])
        for job in jobs:
            values = [method_of(job, spec), *(show(lookup(job.config, k)) for k in keys)]
            metrics = [
                lookup(job.metrics, key) if job.metrics else "" for key in spec["metrics"].values()
            ]
            writer.writerow([job.folder.name, "ok" if job.metrics else "failed", *values, *metrics])


#: What the grid draws of a job's ``trajectories.npz``, where the run has it.
DRAWN = ("demos", "generated", "generalised", "executed_in_units", "goals_in_units")


def _task_points(job: Job) -> tuple[np.ndarray, np.ndarray] | None:
    """The ``(start, goal)`` a job generalised to (``metrics.json``), first two coordinates."""
    task = lookup(job.metrics or {}, "generalisation.task")
    if not isinstance(task, dict):
        return None
    try:
        return np.asarray(task["start"], float)[:2], np.asarray(task["goal"], float)[:2]
    except (KeyError, TypeError, ValueError):
        return None


def _draw_job(ax, saved: dict[str, np.ndarray], job: Job, index: int, several: bool) -> None:
    """One job's generalised path (its own colour, with its task's start and goal, when a
    panel holds several tasks) and, for a robot run, the executed path and the goal it
    followed (moving in an online run)."""
    colour = f"C{index % 10}" if several else "tab:blue"
    first = index == 0
    if "generalised" in saved:
        generalised = saved["generalised"][:, :2]
        label = ("generalised (a colour per task)" if several else "generalised") if first else None
        ax.plot(*generalised.T, color=colour, lw=1.2, ls="--", label=label)
        points = _task_points(job)
        if points is not None:
            ax.plot(*points[0], "o", color=colour, ms=5, label="task start" if first else None)
            ax.plot(*points[1], "X", color=colour, ms=6, label="task goal" if first else None)
    if "executed_in_units" in saved:
        executed = saved["executed_in_units"][:, :2]
        ax.plot(*executed.T, color="tab:purple", lw=1.2, label="executed" if first else None)
    if "goals_in_units" in saved:
        goals = saved["goals_in_units"][:, :2]
        ax.plot(*goals.T, color="tab:green", lw=1.2, label="moving goal" if first else None)
        ax.plot(*goals[-1], "X", color="tab:green", ms=6)


def _drawn(job: Job) -> dict[str, np.ndarray]:
    """The trajectories of ``job`` the grid draws: ``demos`` ``(k, n, d)``, ``generated``
    ``(n, d)`` and, if any, ``generalised``; none (an empty panel, with a warning) when its
    ``trajectories.npz`` cannot be read or lacks them."""
    empty: dict[str, np.ndarray] = {"demos": np.zeros((0, 2, 2)), "generated": np.zeros((0, 2))}
    try:
        saved = load_npz(job.folder / TRAJECTORIES_FILE, DRAWN)
    except NUMPY_READ_ERRORS as err:
        log.warning("summary grid: %s cannot be read (%s)", job.folder / TRAJECTORIES_FILE, err)
        return empty
    shapes = {key: np.shape(value) for key, value in saved.items()}
    if len(shapes.get("demos", ())) != 3 or len(shapes.get("generated", ())) != 2:
        log.warning("summary grid: %s lacks demos or generated", job.folder / TRAJECTORIES_FILE)
        return empty
    return saved


def plot_grid(jobs: Sequence[Job], spec: dict[str, Any], path: Path) -> bool:
    """Panels of trajectories: one row per ``panels`` combination, one column per method."""
    from lfdkit.plotting import pyplot

    plt = pyplot()
    done = [j for j in jobs if j.metrics is not None and (j.folder / TRAJECTORIES_FILE).is_file()]
    if not done:
        return False
    panel_keys = list(spec.get("panels", []))
    methods = _ordered([method_of(j, spec) for j in done], spec.get("order", []))
    combos = list(dict.fromkeys(tuple(show(lookup(j.config, k)) for k in panel_keys) for j in done))
    fig, axes = plt.subplots(
        len(combos),
        len(methods),
        figsize=(3.2 * len(methods) + 0.6, 3.0 * len(combos) + 0.8),
        squeeze=False,
    )
    for r, combo in enumerate(combos):
        for c, method in enumerate(methods):
            ax = axes[r, c]
            ax.set_xticks([])
            ax.set_yticks([])
            matching = [
                j
                for j in done
                if method_of(j, spec) == method
                and tuple(show(lookup(j.config, k)) for k in panel_keys) == combo
            ]
            for i, job in enumerate(matching):
                saved = _drawn(job)
                if i == 0:
                    for k, demo in enumerate(saved["demos"]):
                        label = "demonstrations" if k == 0 else None
                        ax.plot(demo[:, 0], demo[:, 1], color="0.7", lw=0.6, label=label)
                    ax.plot(*saved["generated"][:, :2].T, color="tab:red", lw=1.4, label="learned")
                _draw_job(ax, saved, job, i, len(matching) > 1)
            if r == 0 and c == 0:
                ax.legend(loc="best", fontsize=7)
            ax.set_aspect("equal", adjustable="datalim")
            if r == 0:
                ax.set_title(method, fontsize=11)
            if c == 0:
                names = [key.rsplit(".", 1)[-1] for key in panel_keys]
                ax.set_ylabel(
                    "\n".join(f"{n}={v}" for n, v in zip(names, combo, strict=True)), fontsize=10
                )
    fig.suptitle(spec.get("title", ""), fontsize=12)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.45 / fig.get_figheight()))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    return True


def write_summary(sweep_dir: Path) -> str:
    """Write every summary file into ``sweep_dir``; return the markdown table."""
    jobs = load_jobs(sweep_dir)
    spec = summary_spec(jobs)
    table = aggregate(jobs, spec)
    text = markdown(table, jobs, spec)
    write_text(sweep_dir / "summary.md", text)
    write_tables(table, jobs, spec, sweep_dir)
    plot_grid(jobs, spec, sweep_dir / "summary_grid.png")
    return text


def main(argv: list[str]) -> int:
    """``lfdkit summary DIR``: rebuild the summary of the multirun in ``DIR``."""
    parser = argparse.ArgumentParser(
        prog="lfdkit summary",
        description="Rebuild summary.md, summary.csv, jobs.csv and summary_grid.png of a multirun.",
    )
    parser.add_argument("directory", type=Path, help="the multirun directory (its job folders)")
    args = parser.parse_args(argv)
    print(write_summary(args.directory), end="")
    print(printable(f"written to {args.directory}: {', '.join(SUMMARY_FILES)}"))
    # Like a multirun whose jobs all failed: the files are written, and the exit status says
    # that they summarise nothing.
    return 0 if any(job.metrics is not None for job in load_jobs(args.directory)) else 1


class SummaryCallback(Callback):
    """Hydra callback: write the summary next to the job folders when the multirun ends.

    Every multirun has it (``conf/hydra/callbacks/lfdkit.yaml``, the default ``hydra/callbacks``).
    """

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        sweep_dir = Path(str(config.hydra.sweep.dir))
        try:
            write_summary(sweep_dir)
        except LfdError as err:
            log.error("no multirun summary written: %s", err)
            return
        log.info("multirun summary in %s", sweep_dir / "summary.md")
