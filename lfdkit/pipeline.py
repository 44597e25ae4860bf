"""The run: dataset -> filters -> representation -> learner -> generaliser -> robot -> metrics.

Build one from a config (``Pipeline.from_config(lfdkit.compose([...]))``) or from a finished
run's directory (``Pipeline.from_run_dir("outputs/...")``), then call :meth:`Pipeline.run` to
write a report, or :meth:`Pipeline.generate` / :meth:`Pipeline.generalise` from other code
(a ROS node, a notebook). Trajectories going in and out are in the dataset's own units.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.config import plugin_entries, plugin_params, to_plain
from lfdkit.discovery import load_plugins, untrusted
from lfdkit.errors import CheckpointError, ConfigError, DataError
from lfdkit.filters.chain import FilterChain
from lfdkit.filters.resample import resample_demo
from lfdkit.interrupt import RunInterrupted
from lfdkit.learners.base import Learner
from lfdkit.registry import (
    DATASETS,
    GENERALISERS,
    LEARNERS,
    MAX_INT,
    MAX_SEED,
    METRICS,
    REPRESENTATIONS,
    ROBOTS,
)
from lfdkit.types import Demonstration, DemoSet

log = logging.getLogger(__name__)

LEARNER_DIR = "learner"
PREPROCESS_STATE = "preprocess_state.npz"
CONFIG_FILE = "config.yaml"
#: Learner keys that may differ between an interrupted run and the run that resumes it.
RESUME_MAY_CHANGE = ("resume", "checkpoint", "epochs", "progress", "threads", "checkpoint_every")
#: The config groups that must match for ``learner.resume=true`` to pick a run.
RESUME_MUST_MATCH = ("dataset", "preprocess", "representation", "split", "seed", "learner")
#: More timed calls than this would only make a run slow: the median has long settled.
MAX_TIMING_REPEATS = 10_000


@dataclass
class RunResult:
    """What :meth:`Pipeline.run` produced: nested metrics and named trajectories."""

    output_dir: Path | None
    metrics: dict[str, Any]
    trajectories: dict[str, np.ndarray] = field(default_factory=dict)
    label: str | None = None


def _point(value: Any, what: str, n_dims: int) -> np.ndarray:
    try:
        point = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError) as err:
        raise ConfigError(f"{what} = {value!r} is not a list of numbers") from err
    if point.shape != (n_dims,):
        raise ConfigError(f"{what} = {value!r} needs {n_dims} coordinates (the dataset's dims)")
    if not np.all(np.isfinite(point)):
        raise ConfigError(f"{what} = {value!r} contains NaN or inf")
    return point


def _int_setting(value: Any, key: str, minimum: int, maximum: int = MAX_INT) -> int:
    """A top-level integer setting, checked where it enters."""
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value <= maximum:
        raise ConfigError(f"{key} = {value!r} should be an integer in [{minimum}, {maximum}]")
    return value


def split_demos(demos: DemoSet, n_test: int) -> tuple[DemoSet, DemoSet | None]:
    """Hold out the last ``n_test`` demonstrations of every class."""
    if n_test <= 0:
        return demos, None
    train, test = [], []
    for label in demos.labels:
        chosen = list(demos.with_label(label))
        if n_test >= len(chosen):
            raise ConfigError(
                f"split.n_test={n_test} leaves no training demonstration of class {label!r} "
                f"({len(chosen)} in all); lower split.n_test"
            )
        train += chosen[:-n_test]
        test += chosen[-n_test:]
    return demos.replace(train), demos.replace(test)


class Pipeline:
    """A configured run. ``cfg`` is the composed config (DictConfig or plain dict)."""

    def __init__(self, cfg: Any, output_dir: Path | None = None) -> None:
        self.cfg: dict[str, Any] = to_plain(cfg)
        self.output_dir = output_dir
        load_plugins(plugin_entries(self.cfg))
        c = self.cfg
        self.seed = _int_setting(c.get("seed", 0), "seed", 0, MAX_SEED)
        split = c.get("split") or {}
        if not isinstance(split, dict):
            raise ConfigError(f"split = {split!r} should be a mapping such as {{n_test: 2}}")
        self.n_test = _int_setting(split.get("n_test", 0), "split.n_test", 0)
        self.timing_repeats = _int_setting(
            c.get("timing_repeats", 20), "timing_repeats", 1, MAX_TIMING_REPEATS
        )
        self.dataset = DATASETS.build(*plugin_params("dataset", c["dataset"]))
        self.chain = FilterChain.from_config((c.get("preprocess") or {}).get("filters"))
        self.representation = REPRESENTATIONS.build(
            *plugin_params("representation", c["representation"])
        )
        learner_name, learner_params = plugin_params("learner", c["learner"])
        self.learner_cls = LEARNERS.get(learner_name)
        self.checkpoint = c["learner"].get("checkpoint")
        self.resume = c["learner"].get("resume") or False
        if self.resume and self.checkpoint:
            raise ConfigError(
                "learner.checkpoint loads a finished learner and learner.resume continues a "
                "training: set only one"
            )
        if not isinstance(self.resume, (bool, str)):
            raise ConfigError(
                f"learner.resume = {self.resume!r} should be true, false or a path to a run dir "
                "or a checkpoint file"
            )
        self.learner: Learner | None = (
            None if self.checkpoint else LEARNERS.build(learner_name, learner_params)
        )
        self.generaliser = GENERALISERS.build(*plugin_params("generaliser", c["generaliser"]))
        self.robot = ROBOTS.build(*plugin_params("robot", c["robot"]))
        metric_names = c.get("metrics") or []
        metric_names = [metric_names] if isinstance(metric_names, str) else metric_names
        if not isinstance(metric_names, list) or not all(isinstance(m, str) for m in metric_names):
            raise ConfigError(f"metrics = {metric_names!r} should be a list of metric names")
        if not isinstance(c.get("objective") or "", str):
            raise ConfigError(f"objective = {c['objective']!r} should be a dotted metric name")
        self.metric_names = metric_names
        self.metrics = {name: METRICS.build(name) for name in self.metric_names}
        self.raw: DemoSet | None = None
        self.train: DemoSet | None = None  # preprocessed, as the learner sees them
        self.clean_train: DemoSet | None = None  # preprocessed without train-only steps
        self.test: DemoSet | None = None
        self.fitted = False

    @classmethod
    def from_config(cls, cfg: Any, output_dir: Path | str | None = None) -> Pipeline:
        return cls(cfg, None if output_dir is None else Path(output_dir))

    @classmethod
    def from_run_dir(cls, run_dir: Path | str, trust_plugins: bool = False) -> Pipeline:
        """Rebuild a finished run without its training data: config, preprocessing, learner.

        A run dir's ``config.yaml`` may list ``plugins:``, and importing them runs their code:
        only plugins shipped with lfdkit are imported unless ``trust_plugins=True`` says that
        whoever wrote the run dir is trusted (a :class:`CheckpointError` names them)."""
        import yaml

        from lfdkit import report

        run_dir = Path(run_dir)
        try:
            cfg = yaml.safe_load((run_dir / CONFIG_FILE).read_text())
        except OSError as err:
            raise CheckpointError(f"{run_dir} is not an lfdkit run directory: {err}") from err
        state = report.status(run_dir)
        if state != report.COMPLETE:
            hint = (
                f"; continue its training with learner.resume={run_dir}"
                if (run_dir / "checkpoint").is_dir()
                else ""
            )
            raise CheckpointError(f"{run_dir} did not finish ({state}){hint}")
        foreign = untrusted(plugin_entries(cfg))
        if foreign and not trust_plugins:
            raise CheckpointError(
                f"{run_dir / CONFIG_FILE} lists the plugins {foreign}; importing them runs "
                "their code. If you trust whoever wrote this run dir, load it with "
                "Pipeline.from_run_dir(..., trust_plugins=True)"
            )
        cfg["learner"]["checkpoint"] = str(run_dir / LEARNER_DIR)
        pipeline = cls(cfg)
        pipeline.chain.load(run_dir / PREPROCESS_STATE)
        pipeline.learner = pipeline.learner_cls.load(run_dir / LEARNER_DIR)
        pipeline.fitted = True
        return pipeline

    # -- stages -----------------------------------------------------------------------------

    def _share_output_dir(self) -> None:
        if self.output_dir is None:
            return
        for plugin in (
            self.dataset,
            self.representation,
            self.learner,
            self.generaliser,
            self.robot,
        ):
            setter = getattr(plugin, "set_output_dir", None)
            if setter is not None:
                setter(self.output_dir)

    def validate(self) -> Pipeline:
        """Load the data and check everything its shape decides before any training: the
        label, the split, the generaliser's task points (dims, NaN) and the robot's reach of
        them. Called by :meth:`fit`; an error here costs no training time."""
        if self.raw is None:
            self.raw = self.dataset.load()
        wanted = self.cfg.get("label")
        labels = [str(label) for label in self.raw.labels]
        if wanted is not None and str(wanted) not in labels:
            raise ConfigError(f"label={wanted!r} is not in the data; its classes: {labels}")
        split_demos(self.raw, self.n_test)
        if self.generaliser.active:
            start, goal, vias = self._configured_task(self.raw.n_dims)
            check_reach = getattr(self.robot, "check_reach", None)
            if self.robot.active and check_reach is not None:
                named = {"start": start, "goal": goal}
                named.update({f"via_points[{i}]": via for i, via in enumerate(vias)})
                for key, point in named.items():
                    try:
                        check_reach(point[None], self.raw.units)
                    except DataError as err:
                        raise DataError(f"generaliser.{key} = {point.tolist()}: {err}") from err
        return self

    def fit(self) -> Pipeline:
        """Load, split, preprocess, represent and learn (or load the learner checkpoint)."""
        self.validate()
        assert self.raw is not None
        train_raw, test_raw = split_demos(self.raw, self.n_test)
        self.train_raw = train_raw
        self.train = self.chain.fit_transform(train_raw)
        self.clean_train = self.chain.transform(train_raw)
        self.test = None if test_raw is None else self.chain.transform(test_raw)
        self._share_output_dir()
        started = time.perf_counter()
        if self.checkpoint:
            self.learner = self.learner_cls.load(Path(self.checkpoint))
            self._check_loaded(Path(self.checkpoint))
        else:
            self.representation.fit(self.train)
            training = self.representation.training_set(np.random.default_rng(self.seed))
            if self.resume:
                self._resume_learner()
            self.model.fit(training)
        self.fit_seconds = time.perf_counter() - started
        self.fitted = True
        return self

    def _check_loaded(self, path: Path) -> None:
        """A loaded learner must fit this config: its architecture, classes and dims."""
        self.model.check_compatible(plugin_params("learner", self.cfg["learner"])[1], path)
        assert self.train is not None
        made = self.model.generate(self.label)
        if made.n_dims != self.train.n_dims:
            raise CheckpointError(
                f"the learner in {path} makes {made.n_dims}-D trajectories, but this run's "
                f"preprocessed demonstrations are {self.train.n_dims}-D (check preprocess= and "
                "dataset= against the run that wrote it)"
            )

    def _resume_learner(self) -> None:
        """Point the learner at the checkpoint ``learner.resume`` names (or finds)."""
        resume_from = getattr(self.model, "resume_from", None)
        if resume_from is None:
            raise ConfigError(
                f"learner '{self.cfg['learner']['name']}' fits in one step and cannot resume; "
                "drop learner.resume"
            )
        if self.resume is True:
            source = self.find_resumable()
        else:
            source = Path(str(self.resume))
            if not source.exists():
                raise ConfigError(
                    f"learner.resume={self.resume!r}: no such file or folder; give true (the "
                    "newest interrupted run of this config under outputs/) or the path of a run "
                    "dir or checkpoint"
                )
        log.info("resuming training from %s", source)
        resume_from(source)

    def _resume_signature(self, cfg: dict[str, Any]) -> dict[str, Any]:
        signature = {key: cfg.get(key) for key in RESUME_MUST_MATCH}
        learner = dict(signature["learner"] or {})
        for key in RESUME_MAY_CHANGE:
            learner.pop(key, None)
        signature["learner"] = learner
        return signature

    def find_resumable(self, root: Path | None = None) -> Path:
        """The newest run dir under ``root`` (default ``./outputs``) that was interrupted or
        killed with a training checkpoint, and whose config matches this one's dataset,
        preprocessing, representation, split, seed and learner settings. A run that a finished
        run under ``root`` already resumed is not picked again."""
        import json

        import yaml

        from lfdkit import report

        root = Path.cwd() / "outputs" if root is None else Path(root)
        mine = self._resume_signature(self.cfg)
        resumed = set()
        for metrics_file in root.glob("**/metrics.json"):
            try:
                metrics = json.loads(metrics_file.read_text())
                source = metrics["learner"]["resumed"]["from"]
            except (OSError, ValueError, KeyError, TypeError):
                continue
            if metrics.get("status") == report.COMPLETE:
                resumed.add(Path(source).resolve())
        found, other = [], 0
        for checkpoint in root.glob("**/checkpoint/last.pt"):
            run_dir = checkpoint.parent.parent
            if run_dir == self.output_dir or report.status(run_dir) == report.COMPLETE:
                continue
            if checkpoint.resolve() in resumed:
                continue
            try:
                theirs = yaml.safe_load((run_dir / CONFIG_FILE).read_text())
            except (OSError, yaml.YAMLError):
                continue
            if isinstance(theirs, dict) and self._resume_signature(theirs) == mine:
                found.append((checkpoint.stat().st_mtime, run_dir))
            else:
                other += 1
        if not found:
            extra = f" ({other} interrupted run(s) of other configs)" if other else ""
            raise ConfigError(
                f"learner.resume=true found no interrupted run of this config under {root}"
                f"{extra}; give one: learner.resume=RUN_DIR"
            )
        return max(found)[1]

    @property
    def model(self) -> Learner:
        """The learner, once built or loaded."""
        if self.learner is None:
            raise RuntimeError("the learner is loaded by fit(); call fit() or run() first")
        return self.learner

    @property
    def label(self) -> str | None:
        wanted = self.cfg.get("label")
        labels = self.learner.labels if self.learner is not None else []
        if wanted is None:
            return labels[0] if labels else None
        wanted = str(wanted)
        if labels and wanted not in labels:
            raise ConfigError(f"label={wanted!r} was not learnt; classes learnt: {labels}")
        return wanted

    def generate(self, label: str | None = None, n_points: int | None = None) -> Demonstration:
        """A learned trajectory in dataset units (preprocessing undone)."""
        if not self.fitted:
            self.fit()
        made = self.model.generate(label if label is not None else self.label, n_points)
        positions = self.chain.inverse(made.positions)
        units = self.raw.units if self.raw is not None else made.units
        return Demonstration(positions, made.times, made.label, units, "generated")

    def generalise(
        self,
        start: Sequence[float],
        goal: Sequence[float],
        via_points: Sequence[Sequence[float]] = (),
        trajectory: Demonstration | None = None,
    ) -> Demonstration:
        """The learned (or given) trajectory adapted to ``start``, ``goal`` and via-points."""
        trajectory = trajectory if trajectory is not None else self.generate()
        task = self._task(trajectory.n_dims, start, goal, via_points)
        return self.generaliser.generalise(trajectory, *task, demos=self._demos_in_units())

    def _task(
        self, n_dims: int, start: Any, goal: Any, via_points: Sequence[Any]
    ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        start_point = _point(start, "generaliser.start", n_dims)
        goal_point = _point(goal, "generaliser.goal", n_dims)
        vias = [_point(v, f"generaliser.via_points[{i}]", n_dims) for i, v in enumerate(via_points)]
        return start_point, goal_point, vias

    def _configured_task(self, n_dims: int) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """``generaliser.start``, ``goal`` and ``via_points``, checked for ``n_dims``."""
        node = self.cfg["generaliser"]
        if node.get("start") is None or node.get("goal") is None:
            raise ConfigError(
                f"generaliser '{node['name']}' needs generaliser.start=[...] and "
                "generaliser.goal=[...] (dataset units)"
            )
        via_points = node.get("via_points") or []
        if not isinstance(via_points, list):
            raise ConfigError(f"generaliser.via_points = {via_points!r} should be a list of points")
        return self._task(n_dims, node["start"], node["goal"], via_points)

    def _demos_in_units(self) -> DemoSet | None:
        """The training demonstrations, preprocessed, mapped back to dataset units."""
        if self.train is None:
            return None
        return self.train.replace(
            [d.with_positions(self.chain.inverse(d.positions)) for d in self.train]
        )

    # -- the whole run ----------------------------------------------------------------------

    def _in_units(self, demos: DemoSet, n_points: int) -> np.ndarray:
        return np.stack(
            [
                resample_demo(d.with_positions(self.chain.inverse(d.positions)), n_points).positions
                for d in demos
            ]
        )

    def _score(self, candidate: np.ndarray, references: np.ndarray) -> dict[str, float]:
        scores = {}
        for name, metric in self.metrics.items():
            values = [metric(candidate, ref) for ref in references]
            scores[name] = float(np.mean(values))
        return scores

    def run(self, output_dir: Path | str | None = None) -> RunResult:
        """Fit, generate, generalise, execute and score; write the report if a dir is given.

        With a dir, the run holds it (:func:`lfdkit.report.claim`) and writes ``config.yaml``
        first; a run stopped by Ctrl-C/SIGTERM leaves a partial report marked
        ``status: incomplete`` and raises :class:`~lfdkit.interrupt.RunInterrupted`.
        """
        import yaml

        from lfdkit import report

        if output_dir is not None:
            self.output_dir = Path(output_dir)
        if self.output_dir is None:
            return self._run()
        with report.claim(self.output_dir):
            (self.output_dir / report.METRICS_FILE).unlink(missing_ok=True)  # not final yet
            report.write_text_atomic(
                self.output_dir / CONFIG_FILE, yaml.safe_dump(self.cfg, sort_keys=False)
            )
            try:
                return self._run()
            except RunInterrupted as interrupted:
                report.write_incomplete(
                    self.output_dir,
                    interrupted,
                    {
                        "dataset": self._dataset_report(),
                        "learner": {
                            "name": self.cfg["learner"]["name"],
                            **interrupted.progress,
                        },
                    },
                )
                raise

    def _dataset_report(self) -> dict[str, Any]:
        report_of = getattr(self.dataset, "report", None)
        return dict(report_of()) if report_of is not None else {}

    def _run(self) -> RunResult:
        from lfdkit import report

        if not self.fitted:
            self.fit()
        label = self.label
        generated = self.generate(label)
        durations = []
        for _ in range(self.timing_repeats):
            started = time.perf_counter()
            self.model.generate(label)
            durations.append(time.perf_counter() - started)
        n_points = generated.n_points
        train, clean_train = self.train, self.clean_train
        assert train is not None and clean_train is not None  # set by fit()
        reference_set = self.test if self.test is not None else clean_train
        references = self._in_units(reference_set.with_label(label), n_points)
        metrics: dict[str, Any] = {
            "label": label,
            "units": generated.units,
            "dataset": self._dataset_report(),
            "n_demos": {
                "train": len(train),
                "test": 0 if self.test is None else len(self.test),
            },
            "reproduction": self._score(generated.positions, references),
            "generation_ms": 1000.0 * float(np.median(durations)),
            "fit_seconds": self.fit_seconds,
            "preprocess": self.chain.report(),
            "representation": self.representation.report() if not self.checkpoint else {},
            "learner": {"name": self.model.registry_name, **self.model.report()},
        }
        trajectories = {
            "demos": self._in_units(train, n_points),
            "demo_labels": np.array([str(d.label) for d in train]),
            "reference": references,
            "generated": generated.positions,
            "generated_times": generated.times,
        }
        final = generated
        if self.generaliser.active:
            final = self._run_generaliser(generated, metrics, trajectories)
        if self.robot.active:
            execution = self.robot.execute(final)
            trajectories["commanded"] = execution.commanded
            trajectories["executed"] = execution.executed
            trajectories["executed_times"] = execution.times
            metrics["robot"] = {"name": self.robot.registry_name, **execution.info}
            score_against = getattr(self.robot, "score_against", None)
            if score_against is not None:
                metrics["robot"].update(score_against(final, execution, references))
            self.execution = execution
        result = RunResult(self.output_dir, metrics, trajectories, label)
        if self.output_dir is not None:
            report.write(self, result)
        return result

    def _run_generaliser(
        self, generated: Demonstration, metrics: dict[str, Any], trajectories: dict[str, np.ndarray]
    ) -> Demonstration:
        node = self.cfg["generaliser"]
        via_points = node.get("via_points") or []
        task = self._configured_task(generated.n_dims)
        demos = self._demos_in_units()
        durations = []
        for _ in range(self.timing_repeats):
            started = time.perf_counter()
            generalised = self.generaliser.generalise(generated, *task, demos=demos)
            durations.append(time.perf_counter() - started)
        elapsed = float(np.median(durations))
        if not np.all(np.isfinite(generalised.positions)):
            raise DataError(f"generaliser '{node['name']}' returned NaN or inf")
        from lfdkit.metrics import trajectory as m

        g, base = generalised.positions, generated.positions
        scores = {
            "dca": m.dca(g, base),
            "procrustes": m.procrustes(g, base),
            "start_error": float(np.linalg.norm(g[0] - np.asarray(node["start"], float))),
            "goal_error": float(np.linalg.norm(g[-1] - np.asarray(node["goal"], float))),
            "time_ms": 1000.0 * elapsed,
            **self.generaliser.report(),
        }
        if via_points:
            distances = [
                np.min(np.linalg.norm(g - np.asarray(v, float), axis=1)) for v in via_points
            ]
            scores["via_point_error"] = float(np.max(distances))
        metrics["generalisation"] = {"name": node["name"], **scores}
        trajectories["generalised"] = g
        return generalised
