"""Where a run's numbers go besides its report: the ``logger=`` config group.

A logger takes the run's parameters (the composed config, flattened to dotted keys), the
learner's per-epoch training rows (the GAN's losses, ``step`` = the epoch) and the run's
final metrics (the numbers of ``metrics.json``, flattened to dotted keys), and is closed
at the end of the run:

* ``csv`` (the default, always on): the training rows in ``<learner>_training.csv`` in the
  run dir (``gan_training.csv``, one row per epoch); the parameters and final metrics are
  the run's ``config.yaml`` and ``metrics.json``, which every run writes;
* ``tensorboard``: also an event file in ``<run dir>/tensorboard/`` (``tensorboard
  --logdir outputs``): the rows as scalars ``<learner>_training/<column>`` over the epochs,
  the final metrics as scalars, the config as text;
* ``mlflow``: also an MLflow run in a local file store (``outputs/mlruns`` by default, no
  server; ``MLFLOW_ALLOW_FILE_STORE=true mlflow ui --backend-store-uri outputs/mlruns``):
  parameters, the rows as metric histories, the final metrics, and the run dir's name as the
  run name. MLflow 3.8 and later keep that file store in maintenance mode and refuse it
  unless ``MLFLOW_ALLOW_FILE_STORE`` is set: a ``file:`` store sets it for the run (any other
  ``logger.tracking_uri``, a server or ``sqlite:///...``, is used as it is).

tensorboard and mlflow are optional packages (``pip install lfdkit[loggers]``). The rows are
logged once training ends (or is interrupted), not live.
"""

from __future__ import annotations

import csv
import logging
import math
import os
import time
from abc import ABC, abstractmethod
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lfdkit.atomic import atomic_path, own_folder
from lfdkit.errors import ConfigError, OutputError

if TYPE_CHECKING:
    from lfdkit.pipeline import Pipeline

log = logging.getLogger(__name__)

#: The name of the step column of the CSV logger's files: every stepped series is per epoch.
STEP_COLUMN = "epoch"
#: The extra that installs the optional loggers' packages.
EXTRA_HINT = "pip install lfdkit[loggers]"


class RunLogger(ABC):
    """One place a run's numbers are logged to (see the module doc)."""

    @abstractmethod
    def log_params(self, params: Mapping[str, Any]) -> None:
        """The run's parameters: dotted keys, plain values (numbers, strings, None, lists)."""

    @abstractmethod
    def log_metrics(
        self, metrics: Mapping[str, float], step: int | None = None, prefix: str = ""
    ) -> None:
        """Numbers ``metrics`` at ``step`` (an epoch) of the series ``prefix``; ``step`` None:
        the run's final metrics."""

    @abstractmethod
    def close(self, status: str = "complete") -> None:
        """Write what is buffered and release the files; ``status`` is the report's
        (:func:`lfdkit.report.read_metrics`: ``complete``, ``incomplete`` for an interrupted
        run, ``unfinished`` for one that failed)."""


class CsvLogger(RunLogger):
    """The stepped series as ``<prefix>.csv`` in the run dir, one row per step (the step in
    column ``epoch``, then the metrics in the order first logged). The parameters and the
    final metrics are left to the run's own ``config.yaml`` and ``metrics.json``."""

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = Path(run_dir)
        self._rows: dict[str, list[dict[str, float]]] = {}

    def log_params(self, params: Mapping[str, Any]) -> None:
        """Nothing to add: ``config.yaml`` in the run dir holds the parameters."""

    def log_metrics(
        self, metrics: Mapping[str, float], step: int | None = None, prefix: str = ""
    ) -> None:
        if step is None:  # final metrics: metrics.json holds them
            return
        self._rows.setdefault(prefix or "metrics", []).append({STEP_COLUMN: step, **metrics})

    def close(self, status: str = "complete") -> None:
        own_folder(self.run_dir)
        for name, rows in self._rows.items():
            columns = list(dict.fromkeys(key for row in rows for key in row))
            with atomic_path(self.run_dir / f"{name}.csv") as tmp, tmp.open("w", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=columns)
                writer.writeheader()
                writer.writerows(rows)
        self._rows.clear()


def _require(module: str, logger: str) -> Any:
    """``module`` imported, or a one-line :class:`ConfigError` naming the extra."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise ConfigError(
            f"logger={logger} needs the {module.split('.')[0]} package, which is not installed: "
            f"{EXTRA_HINT} (or choose logger=csv)"
        ) from err


class TensorBoardLogger(RunLogger):
    """An event file in ``<run_dir>/<folder>`` (torch's ``SummaryWriter``)."""

    def __init__(self, run_dir: Path, folder: str = "tensorboard") -> None:
        _require("tensorboard", "tensorboard")
        from torch.utils.tensorboard import SummaryWriter

        self.folder = Path(run_dir) / folder
        self._writer = SummaryWriter(log_dir=str(own_folder(self.folder)))
        self._last_step = 0

    def log_params(self, params: Mapping[str, Any]) -> None:
        text = "\n".join(f"    {key}: {value}" for key, value in params.items())
        self._writer.add_text("config", text)

    def log_metrics(
        self, metrics: Mapping[str, float], step: int | None = None, prefix: str = ""
    ) -> None:
        if step is not None:
            self._last_step = max(self._last_step, step)
        at = self._last_step if step is None else step
        for key, value in metrics.items():
            self._writer.add_scalar(f"{prefix}/{key}" if prefix else key, value, at)

    def close(self, status: str = "complete") -> None:
        self._writer.close()


class MlflowLogger(RunLogger):
    """An MLflow run in the store ``tracking_uri`` (a local folder by default)."""

    #: MLflow's run status for the report's status (any other: FAILED).
    RUN_STATUS = {"complete": "FINISHED", "incomplete": "KILLED"}
    #: The longest parameter value MLflow keeps; longer ones are cut (with "...").
    MAX_PARAM = 6000

    def __init__(self, run_dir: Path, tracking_uri: str | None, experiment: str) -> None:
        self._mlflow = _require("mlflow", "mlflow")
        from mlflow.tracking import MlflowClient

        uri = tracking_uri or (Path.cwd() / "outputs" / "mlruns").as_uri()
        self.tracking_uri = uri
        if uri.startswith("file:"):  # MLflow >= 3.8 refuses its file store without this
            os.environ.setdefault("MLFLOW_ALLOW_FILE_STORE", "true")
        if uri.startswith(("http:", "https:")):  # a server that is down: fail in seconds
            os.environ.setdefault("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "1")
            os.environ.setdefault("MLFLOW_HTTP_REQUEST_TIMEOUT", "10")
        self._client = MlflowClient(tracking_uri=uri)
        try:
            found = self._client.get_experiment_by_name(experiment)
            experiment_id = (
                found.experiment_id if found else self._client.create_experiment(experiment)
            )
            run = self._client.create_run(experiment_id, run_name=Path(run_dir).name)
        except OSError:
            raise
        except Exception as err:  # MLflow's own errors (a server down, a bad store)
            raise OutputError(
                f"logger=mlflow: cannot start a run in {uri} ({' '.join(str(err).split())[:200]})"
            ) from err
        self.run_id = run.info.run_id
        self._client.set_tag(self.run_id, "lfdkit.run_dir", str(run_dir))

    def log_params(self, params: Mapping[str, Any]) -> None:
        from mlflow.entities import Param

        cut = [
            Param(key, text if len(text) <= self.MAX_PARAM else text[: self.MAX_PARAM - 3] + "...")
            for key, text in ((key, str(value)) for key, value in params.items())
        ]
        for start in range(0, len(cut), 100):  # MLflow takes at most 100 per batch
            self._client.log_batch(self.run_id, params=cut[start : start + 100])

    def log_metrics(
        self, metrics: Mapping[str, float], step: int | None = None, prefix: str = ""
    ) -> None:
        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        batch = [
            Metric(f"{prefix}/{key}" if prefix else key, float(value), now, step or 0)
            for key, value in metrics.items()
        ]
        for start in range(0, len(batch), 1000):  # MLflow takes at most 1000 per batch
            self._client.log_batch(self.run_id, metrics=batch[start : start + 1000])

    def close(self, status: str = "complete") -> None:
        self._client.set_terminated(self.run_id, self.RUN_STATUS.get(status, "FAILED"))


#: The ``logger.name`` options (``conf/logger/<name>.yaml``); csv runs with each of them.
NAMES = ("csv", "tensorboard", "mlflow")


def build(cfg: Mapping[str, Any], run_dir: Path) -> list[RunLogger]:
    """The loggers of the config's ``logger:`` node: csv, and the one it names."""
    node = dict(cfg.get("logger") or {"name": "csv"})
    name = node.get("name", "csv")
    loggers: list[RunLogger] = [CsvLogger(run_dir)]
    if name == "csv":
        return loggers
    if name in ("tensorboard", "mlflow"):
        try:
            if name == "tensorboard":
                folder = str(node.get("folder") or "tensorboard")
                loggers.append(TensorBoardLogger(run_dir, folder))
            else:
                experiment = node.get("experiment") or cfg.get("study") or "lfdkit"
                loggers.append(MlflowLogger(run_dir, node.get("tracking_uri"), str(experiment)))
        except OSError as err:  # a folder or store that cannot be made: one line
            where = node.get("folder") if name == "tensorboard" else node.get("tracking_uri")
            raise OutputError(
                f"logger={name}: cannot write to {where or run_dir} ({err.strerror or err})"
            ) from err
    else:
        from lfdkit.names import did_you_mean

        raise ConfigError(
            f"logger.name={name!r} is not a logger.{did_you_mean(str(name), NAMES)} "
            f"Loggers: {', '.join(NAMES)}"
        )
    return loggers


def numbers(metrics: Mapping[str, Any]) -> dict[str, float]:
    """The finite numbers of ``metrics`` (nested), flattened to dotted keys; booleans,
    labels and lists left out."""
    from lfdkit.report import flatten

    return {
        key: float(value)
        for key, value in flatten(dict(metrics)).items()
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    }


def params(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The config flattened to dotted keys (lists kept as values)."""
    from lfdkit.report import flatten

    return flatten(dict(cfg))


@contextmanager
def logging_run(pipeline: Pipeline) -> Iterator[list[RunLogger]]:
    """The loggers of ``pipeline``'s run into its output dir: the parameters are logged on
    entry; on exit (a finished or an interrupted run) the learner's training rows and the
    numbers of ``metrics.json``, then every logger is closed."""
    from lfdkit.report import read_metrics

    out = pipeline.output_dir
    assert out is not None, "logging_run needs a pipeline with an output_dir"
    loggers = build(pipeline.cfg, out)
    try:
        for logger in loggers:
            logger.log_params(params(pipeline.cfg))
        yield loggers
    finally:
        learner = pipeline.learner
        rows = list(getattr(learner, "history", None) or [])
        prefix = f"{getattr(learner, 'registry_name', 'learner')}_training"
        metrics, state = read_metrics(out)
        for logger in loggers:
            for row in rows:
                step = int(row[STEP_COLUMN])
                logger.log_metrics(
                    {k: v for k, v in row.items() if k != STEP_COLUMN}, step=step, prefix=prefix
                )
            if metrics is not None:
                logger.log_metrics(numbers(metrics))
            logger.close(state)
