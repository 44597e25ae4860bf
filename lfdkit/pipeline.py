"""The run: dataset -> filters -> representation -> learner -> generaliser -> robot -> metrics.

Build one from a config (``Pipeline.from_config(lfdkit.compose([...]))``) or from a finished
run's directory (``Pipeline.from_run_dir("outputs/...")``), then call :meth:`Pipeline.run` to
write a report, or :meth:`Pipeline.generate` / :meth:`Pipeline.generalise` from other code
(a ROS node, a notebook). Trajectories going in and out are in the dataset's own units.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.budget import check_memory, trajectory_bytes
from lfdkit.config import PLUGIN_GROUPS, override, plugin_entries, plugin_params, to_plain
from lfdkit.datasets.base import Dataset
from lfdkit.discovery import untrusted
from lfdkit.errors import CheckpointError, ConfigError, DataError
from lfdkit.evaluation import median_ms, score, score_channels, score_generalisation
from lfdkit.filters.chain import FilterChain
from lfdkit.filters.resample import resample_demo
from lfdkit.generalisers.base import Generaliser
from lfdkit.interrupt import RunInterrupted
from lfdkit.learners.base import Learner
from lfdkit.metrics.base import Metric
from lfdkit.plugin import Forward, Plugin
from lfdkit.reading import read_yaml
from lfdkit.registry import METRICS
from lfdkit.representations.base import Representation
from lfdkit.robots.base import Execution, Robot
from lfdkit.rundir import (
    CONFIG_FILE,
    LEARNER_DIR,
    PREPROCESS_STATE,
    TRAINING_CHECKPOINT,
    outputs_root,
)
from lfdkit.stages import Stages, build_stages
from lfdkit.task import Task, quaternion, resolve_task
from lfdkit.types import Demonstration, DemoSet

log = logging.getLogger(__name__)


#: Samples of a learner that draws them (``Learner.draws_samples``) kept in the report
#: (``trajectories.npz`` ``samples``, drawn in ``learned.png`` and ``overview.png``), seed 0.
SAMPLES_SHOWN = 8


@dataclass
class RunResult:
    """What :meth:`Pipeline.run` produced, all that :func:`lfdkit.report.write` needs.

    Attributes:
        output_dir: where the report goes (``None``: no report).
        metrics: nested metrics (``metrics.json``).
        trajectories: named arrays (``trajectories.npz``), dataset units.
        label: the class that was generated.
        config: the run's plain config (``config.yaml``).
        learner, chain: the fitted learner and filter chain (``learner/``,
            ``preprocess_state.npz``).
        raw: the training split as loaded (the figures' raw-data panel).
        preprocessing: what the filters give the figures (:meth:`FilterChain.figure_data`).
        plugins: the run's plugins; the report calls their :meth:`Plugin.draw_figures`.
        objective: the value of the config's ``objective`` (``None`` without one).
    """

    output_dir: Path | None
    metrics: dict[str, Any]
    trajectories: dict[str, np.ndarray] = field(default_factory=dict)
    label: str | None = None
    config: dict[str, Any] = field(default_factory=dict)
    learner: Learner | None = None
    chain: FilterChain | None = None
    raw: DemoSet | None = None
    preprocessing: dict[str, Any] = field(default_factory=dict)
    plugins: list[Plugin] = field(default_factory=list)
    objective: float | None = None


def expected_drawing(demos: DemoSet, task: Task | None) -> np.ndarray:
    """The points a run is expected to draw, ``(n, n_dims)`` dataset units, before anything
    is learnt: the demonstrations, or with a task its points and the demonstrations mapped
    onto its chord (moved to its middle, scaled by the chord's length ratio), for the robot's
    placement (:meth:`lfdkit.robots.base.Robot.place`)."""
    points = np.concatenate([d.positions for d in demos])
    if task is None:
        return points
    starts = np.stack([d.positions[0] for d in demos]).mean(axis=0)
    goals = np.stack([d.positions[-1] for d in demos]).mean(axis=0)
    chord = float(np.linalg.norm(goals - starts))
    ratio = float(np.linalg.norm(task.goal - task.start)) / chord if chord > 0 else 1.0
    moved = (points - 0.5 * (starts + goals)) * ratio + 0.5 * (task.start + task.goal)
    return np.concatenate(
        [moved, task.start[None], task.goal[None], *(v[None] for v in task.via_points)]
    )


def channel_arrays(name: str, trajectory: Demonstration) -> dict[str, np.ndarray]:
    """``trajectory``'s channels for ``trajectories.npz``: ``<name>_orientations`` (xyzw),
    ``<name>_gripper``, ``<name>_joints`` (and ``<name>_joint_names``), those it carries."""
    arrays = {f"{name}_{channel}": value for channel, value in trajectory.channels.items()}
    if trajectory.joint_names is not None:
        arrays[f"{name}_joint_names"] = np.array(trajectory.joint_names, dtype=str)
    return arrays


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


def read_run_config(run_dir: Path) -> dict[str, Any]:
    """The ``config.yaml`` of ``run_dir``; :class:`CheckpointError` naming the file, and the
    key, when it is missing, not YAML, or not a config with a plugin per group."""
    config_file = run_dir / CONFIG_FILE
    try:
        cfg = read_yaml(config_file)
    except (OSError, ValueError) as err:
        raise CheckpointError(f"{run_dir} is not an lfdkit run directory: {err}") from err
    if not isinstance(cfg, dict):
        raise CheckpointError(
            f"{config_file} is damaged: it holds {type(cfg).__name__} {str(cfg)[:40]!r}, not a "
            "config mapping; re-run the run that wrote it"
        )
    for group in PLUGIN_GROUPS:
        node = cfg.get(group)
        if not isinstance(node, dict) or not isinstance(node.get("name"), str):
            found = "lacks it" if group not in cfg else f"has {group} = {str(node)[:40]!r}"
            raise CheckpointError(
                f"{config_file} is damaged: key '{group}' should be a mapping naming the "
                f"plugin ({group}: {{name: ...}}), the file {found}; re-run the run that wrote it"
            )
    return cfg


class Pipeline:
    """A configured run. ``cfg`` is the composed config (DictConfig or plain dict)."""

    def __init__(self, cfg: Any, output_dir: Path | None = None) -> None:
        self.cfg: dict[str, Any] = to_plain(cfg)
        self.output_dir = output_dir
        #: The run's plugins and settings (:func:`lfdkit.stages.build_stages`).
        self.stages: Stages = build_stages(self.cfg)
        self.raw: DemoSet | None = None
        self.train_raw: DemoSet | None = None  # the training split, as loaded
        self.test_raw: DemoSet | None = None
        self.train: DemoSet | None = None  # preprocessed, as the learner sees them
        self.clean_train: DemoSet | None = None  # preprocessed without train-only steps
        self.test: DemoSet | None = None
        #: The config's generalisation task, resolved once by :meth:`validate`.
        self.resolved_task: Task | None = None
        #: How the robot placed the drawing to reach it (``Robot.place``; empty: as given).
        self.placement: dict[str, Any] = {}
        self.fitted = False
        self.fit_seconds = 0.0  # fitting or loading the learner, by fit()
        self.execution: Execution | None = None  # what the robot did, by run()

    # The stages, read (and the learner set) through the pipeline: ``pipeline.chain`` is
    # ``pipeline.stages.chain``.
    dataset: Forward[Dataset] = Forward("stages", settable=True)
    chain: Forward[FilterChain] = Forward("stages", settable=True)
    representation: Forward[Representation] = Forward("stages", settable=True)
    learner_cls: Forward[type[Learner]] = Forward("stages", settable=True)
    #: The learner: built from the config, or loaded by :meth:`fit` / :meth:`from_run_dir`.
    learner: Forward[Learner | None] = Forward("stages", settable=True)
    generaliser: Forward[Generaliser] = Forward("stages", settable=True)
    robot: Forward[Robot] = Forward("stages", settable=True)
    metrics: Forward[dict[str, Metric]] = Forward("stages", settable=True)

    @classmethod
    def from_config(cls, cfg: Any, output_dir: Path | str | None = None) -> Pipeline:
        return cls(cfg, None if output_dir is None else Path(output_dir))

    @classmethod
    def from_run_dir(
        cls,
        run_dir: Path | str,
        trust_plugins: bool = False,
        opt_in: str = "load it with Pipeline.from_run_dir(..., trust_plugins=True)",
    ) -> Pipeline:
        """Rebuild a finished run without its training data: config, preprocessing, learner.

        A run dir's ``config.yaml`` may list ``plugins:``, and importing them runs their code:
        only plugins shipped with lfdkit are imported unless ``trust_plugins=True`` says that
        whoever wrote the run dir is trusted (a :class:`CheckpointError` names them and ends
        with ``opt_in``, how the caller says so: a command gives its own spelling)."""
        from lfdkit import report

        run_dir = Path(run_dir)
        cfg = read_run_config(run_dir)
        state = report.status(run_dir)
        if state != report.COMPLETE:
            hint = (
                f"; continue its training with {override('checkpoint.resume', run_dir)}"
                if (run_dir / TRAINING_CHECKPOINT).is_file()
                else ""
            )
            raise CheckpointError(f"{run_dir} did not finish ({state}){hint}")
        foreign = untrusted(plugin_entries(cfg))
        if foreign and not trust_plugins:
            raise CheckpointError(
                f"{run_dir / CONFIG_FILE} lists the plugins {foreign}; importing them runs "
                f"their code. If you trust whoever wrote this run dir, {opt_in}"
            )
        cfg["checkpoint"] = {"load": str(run_dir / LEARNER_DIR), "resume": False}
        try:
            pipeline = cls(cfg)
        except ConfigError as err:
            raise CheckpointError(
                f"{run_dir / CONFIG_FILE} holds a config lfdkit cannot build ({err}); it was "
                "edited or written by another lfdkit version: re-run the run that wrote it"
            ) from err
        pipeline.chain.load(run_dir / PREPROCESS_STATE)
        pipeline.learner = pipeline.learner_cls.load(run_dir / LEARNER_DIR)
        pipeline.fitted = True
        return pipeline

    # -- stages -----------------------------------------------------------------------------

    @property
    def plugins(self) -> list[Plugin]:
        """The run's plugins, in stage order (the learner once built or loaded)."""
        stages = (self.dataset, self.representation, self.learner, self.generaliser, self.robot)
        return [plugin for plugin in stages if plugin is not None]

    def _share_output_dir(self) -> None:
        if self.output_dir is None:
            return
        for plugin in self.plugins:
            plugin.set_output_dir(self.output_dir)

    def validate(self) -> Pipeline:
        """Load, split and preprocess the data, and check everything its shape decides before
        any training: the label, the split, the memory the run needs, the generaliser's
        dimensions and task (resolved here, once: :attr:`resolved_task`) and the robot's reach
        of its points. Called by :meth:`fit`; an error here costs no training time."""
        if self.train is not None:
            return self
        if self.raw is None:
            self.raw = self.dataset.load()
        wanted = self.cfg.get("label")
        labels = [str(label) for label in self.raw.labels]
        if wanted is not None and str(wanted) not in labels:
            raise ConfigError(f"label={wanted!r} is not in the data; its classes: {labels}")
        train_raw, test_raw = split_demos(self.raw, self.stages.n_test)
        self._check_memory()
        if self.generaliser.active:
            dims = self.generaliser.dims
            if dims is not None and self.raw.n_dims not in dims:
                name = self.cfg["generaliser"]["name"]
                raise DataError(
                    f"generaliser '{name}' works on {' or '.join(f'{d}D' for d in dims)} "
                    f"trajectories, but the demonstrations are {self.raw.n_dims}D; use "
                    "generaliser=none (or dmp, promp) for them"
                )
        prepared = self._preprocess(train_raw, test_raw)
        task = None
        label = str(wanted) if wanted is not None else labels[0]
        in_units = self._in_dataset_units(prepared[0]).with_label(label)
        if self.generaliser.active:
            task = resolve_task(self.stages.task, self.raw.n_dims, in_units)
        placement: dict[str, Any] = {}
        if self.robot.active:
            placement = self.robot.place(expected_drawing(in_units, task), self.raw.units)
            if placement:
                log.info(
                    "robot %s: the drawing would leave the arm's workspace; centred on "
                    "robot.origin at %.3g m per dataset unit (%s; robot.placement=fixed keeps it as given)",
                    self.robot.registry_name,
                    placement["scale"],
                    self.raw.units or "unit",
                )
            if task is not None:
                self._check_task_reach(task)
        # Kept only once everything is checked: a pipeline that failed validation holds nothing.
        self.train_raw, self.test_raw = train_raw, test_raw
        self.train, self.clean_train, self.test = prepared
        self.resolved_task = task
        self.placement = placement
        return self

    def _preprocess(
        self, train_raw: DemoSet, test_raw: DemoSet | None
    ) -> tuple[DemoSet, DemoSet, DemoSet | None]:
        """The filter chain fitted on the training split: ``(train, clean_train, test)``."""
        assert self.raw is not None
        labels = ", ".join(repr(label) for label in self.raw.labels)
        log.info(
            "dataset %s: %d %dD demonstrations of %s",
            self.cfg["dataset"]["name"],
            len(self.raw),
            self.raw.n_dims,
            labels,
        )
        steps = " -> ".join(name for name, _ in self.chain) or "none"
        log.info("preprocessing: %s", steps)
        train = self.chain.fit_transform(train_raw)
        for step, n_dims in self.chain.skipped:
            log.info(
                "preprocessing: step '%s' left out (it runs on %s-D input; this is %d-D)",
                step,
                "/".join(map(str, self.chain.dims[step] or ())),
                n_dims,
            )
        clean = self.chain.transform(train_raw)
        return train, clean, None if test_raw is None else self.chain.transform(test_raw)

    def _check_task_reach(self, task: Task) -> None:
        """The robot reaches the task's start, goal and via-points (dataset units)."""
        assert self.raw is not None
        named = {"start": task.start, "goal": task.goal}
        named.update({f"via_points[{i}]": via for i, via in enumerate(task.via_points)})
        for key, point in named.items():
            try:
                self.robot.check_reach(point[None], self.raw.units)
            except DataError as err:
                raise DataError(f"task.{key} = {point.round(6).tolist()}: {err}") from err

    def _check_memory(self) -> None:
        """Refuse, before anything trains, a run whose trajectories or scores cannot fit in
        memory (:func:`lfdkit.budget.check_memory`): the demonstrations, held in a few copies
        at their longest (the stages' ``output_points``: a resampling filter, the
        representation, the learner), and each metric's peak on trajectories of that length
        (DTW of two 100,000-point demonstrations: 150 GiB)."""
        assert self.raw is not None
        longest = max(demo.n_points for demo in self.raw)
        n_points = self.representation.output_points(self.chain.output_points(longest))
        if self.learner is not None:  # (a checkpoint's learner is known once loaded)
            n_points = self.learner.output_points(n_points)
        held = max(longest, n_points)
        remedy = "resample them (preprocess.filters.resample.n_points) or lower learner.n_points"
        check_memory(
            trajectory_bytes(len(self.raw) * held, self.raw.n_dims, copies=6),
            f"the run's {len(self.raw)} demonstrations of up to {held} points",
            remedy,
        )
        scored = dict(self.metrics)
        if self.generaliser.active or self.robot.active:  # both are scored by dca, procrustes
            scored.update({name: METRICS.build(name) for name in ("dca", "procrustes")})
        for name, metric in scored.items():
            check_memory(
                metric.peak_bytes(n_points, n_points),
                f"metric '{name}' on the run's {n_points}-point trajectories",
                "resample the demonstrations (preprocess.filters.resample.n_points), lower "
                f"learner.n_points or leave '{name}' out of metrics",
            )

    def fit(self) -> Pipeline:
        """Load, split, preprocess (:meth:`validate`), represent and learn (or load the
        learner checkpoint)."""
        self.validate()
        self._share_output_dir()
        started = time.perf_counter()
        if self.stages.checkpoint:
            path = Path(self.stages.checkpoint)
            if (path / CONFIG_FILE).is_file() and (path / LEARNER_DIR).is_dir():
                path = path / LEARNER_DIR  # a run dir names its learner, as checkpoint.resume does
            log.info("learner %s: loading %s", self.cfg["learner"]["name"], path)
            self.learner = self.learner_cls.load(path)
            self._check_loaded(path)
        else:
            assert self.train is not None  # set by validate()
            self.representation.fit(self.train)
            training = self.representation.training_set(np.random.default_rng(self.stages.seed))
            log.info(
                "representation %s: %d training trajectories from %d demonstrations",
                self.cfg["representation"]["name"],
                len(training),
                len(self.train),
            )
            if self.stages.resume:
                self._resume_learner()
            log.info("learner %s: fitting", self.cfg["learner"]["name"])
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
        """Point the learner at the checkpoint ``checkpoint.resume`` names (or finds)."""
        if not self.model.resumable:
            raise ConfigError(
                f"learner '{self.cfg['learner']['name']}' fits in one step and cannot resume; "
                "drop checkpoint.resume"
            )
        if self.stages.resume is True:
            source = self.find_resumable()
        else:
            source = Path(str(self.stages.resume))
            if not source.exists():
                raise ConfigError(
                    f"checkpoint.resume={self.stages.resume!r}: no such file or folder; give true (the "
                    "newest interrupted run of this config under outputs/) or the path of a run "
                    "dir or checkpoint"
                )
        log.info("resuming training from %s", source)
        self.model.resume_from(source)

    def find_resumable(self, root: Path | None = None) -> Path:
        """The newest interrupted run of this config under ``root`` (default: the runs' root,
        :func:`lfdkit.rundir.outputs_root`), see :func:`lfdkit.resume.find_resumable`."""
        from lfdkit.resume import find_resumable

        root = outputs_root() if root is None else Path(root)
        return find_resumable(self.cfg, root, exclude=self.output_dir)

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
        if made.channels:
            return made.replace(positions=positions, units=units, source="generated")
        return Demonstration(positions, made.times, made.label, units, "generated")

    def generalise(
        self,
        start: Sequence[float] | None = None,
        goal: Sequence[float] | None = None,
        via_points: Sequence[Sequence[float]] = (),
        trajectory: Demonstration | None = None,
        orientations: tuple[Sequence[float], Sequence[float]] | None = None,
    ) -> Demonstration:
        """The learned (or given) trajectory adapted to ``start``, ``goal`` and via-points,
        and with ``orientations`` (``(start, goal)`` quaternions xyzw) its orientations turned
        to begin and end there (:mod:`lfdkit.generalisers.base`).

        Without ``start`` and ``goal``, the config's ``task:`` (given or derived from the
        demonstrations, :mod:`lfdkit.task`) is used.
        """
        if not self.generaliser.active:
            raise ConfigError(
                f"generaliser={self.cfg['generaliser']['name']} adapts nothing, so the start, "
                "goal and via-points would be ignored; build the pipeline with "
                "generaliser=affine (or dmp, promp)"
            )
        trajectory = trajectory if trajectory is not None else self.generate()
        task = self.task(trajectory.n_dims, start, goal, via_points)
        if orientations is not None:
            task = dataclasses.replace(
                task,
                start_orientation=quaternion(orientations[0], "start orientation"),
                goal_orientation=quaternion(orientations[1], "goal orientation"),
            )
        return self.generaliser.generalise(trajectory, task, demos=self._demos_in_units())

    def task(
        self,
        n_dims: int,
        start: Sequence[float] | None = None,
        goal: Sequence[float] | None = None,
        via_points: Sequence[Sequence[float]] = (),
        label: str | None = None,
    ) -> Task:
        """The generalisation task: the given points, else the config's ``task:`` node (points
        derived from the demonstrations of ``label``, default the run's class). The config's
        task is resolved once, by :meth:`validate`, and returned as it is afterwards."""
        given = start is not None or goal is not None
        known = self.resolved_task
        if not given and label is None and known is not None and known.start.shape == (n_dims,):
            return known
        if given:
            node = {
                **self.stages.task,
                "start": start,
                "goal": goal,
                "via_points": list(via_points),
            }
        else:
            node = self.stages.task
        demos = self._demos_in_units()
        if demos is not None:
            label = label if label is not None else self.label
            demos = demos.with_label(label) if label is not None else demos
        return resolve_task(node, n_dims, demos)

    def _demos_in_units(self) -> DemoSet | None:
        """The training demonstrations, preprocessed, mapped back to dataset units."""
        return None if self.train is None else self._in_dataset_units(self.train)

    def _in_dataset_units(self, demos: DemoSet) -> DemoSet:
        """Preprocessed ``demos`` mapped back to dataset units."""
        return demos.replace([d.with_positions(self.chain.inverse(d.positions)) for d in demos])

    # -- the whole run ----------------------------------------------------------------------

    def _in_units(self, demos: DemoSet, n_points: int) -> np.ndarray:
        return np.stack(
            [
                resample_demo(d.with_positions(self.chain.inverse(d.positions)), n_points).positions
                for d in demos
            ]
        )

    def run(self, output_dir: Path | str | None = None, claim: bool = True) -> RunResult:
        """Fit, generate, generalise, execute and score; write the report if a dir is given.

        With a dir, the run holds it (:func:`lfdkit.report.claim`; ``claim=False``: the caller
        holds it already, as the CLI does) and writes ``config.yaml`` first; a run stopped by
        Ctrl-C/SIGTERM leaves a partial report marked ``status: incomplete`` and raises
        :class:`~lfdkit.interrupt.RunInterrupted`.
        """
        from lfdkit import report

        if output_dir is not None:
            self.output_dir = Path(output_dir)
        if self.output_dir is None:
            return self._run()
        if not claim:
            return self._run_into(self.output_dir)
        with report.claim(self.output_dir):
            return self._run_into(self.output_dir)

    def _run_into(self, out: Path) -> RunResult:
        """:meth:`run` into ``out``, which this process holds, with the run's loggers
        (:func:`lfdkit.loggers.logging_run`)."""
        from lfdkit.loggers import logging_run

        with logging_run(self):
            return self._report_into(out)

    def _report_into(self, out: Path) -> RunResult:
        from lfdkit import report

        report.begin(out, self.cfg)
        try:
            result = self._run()
        except RunInterrupted as interrupted:
            report.write_incomplete(
                out,
                interrupted,
                {
                    "dataset": self._dataset_report(),
                    "learner": {"name": self.cfg["learner"]["name"], **interrupted.progress},
                },
            )
            raise
        figures = report.draws_figures(self.cfg)
        log.info("writing the report%s", " and figures" if figures else "")
        report.write(result, out, begun=True)
        return result

    def _dataset_report(self) -> dict[str, Any]:
        """What was loaded (every dataset: its name, classes, dimensions and units), then what
        the dataset itself reports (files read and skipped)."""
        loaded: dict[str, Any] = {"name": str(self.cfg["dataset"]["name"])}
        if self.raw is not None:
            loaded.update(
                labels=[str(label) for label in self.raw.labels],
                n_dims=self.raw.n_dims,
                units=self.raw.units,
            )
        return {**loaded, **self.dataset.report()}

    def _run(self) -> RunResult:
        from lfdkit.report import objective_value

        if not self.fitted:
            self.fit()
        label = self.label
        generated = self.generate(label)
        generation_ms, _ = median_ms(lambda: self.model.generate(label), self.stages.timing_repeats)
        n_points = generated.n_points
        train, clean_train = self.train, self.clean_train
        if train is None or clean_train is None:  # rebuilt by from_run_dir: no data to score
            raise ConfigError(
                "a pipeline rebuilt from a run dir holds no demonstrations to score against: "
                "use its generate() and generalise(), or run the run's config again "
                "(Pipeline.from_config)"
            )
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
            "reproduction": score(self.metrics, generated.positions, references),
            "metric_units": {
                name: metric.unit_of(generated.units) if hasattr(metric, "unit_of") else ""
                for name, metric in self.metrics.items()
            },
            "generation_ms": generation_ms,
            "fit_seconds": self.fit_seconds,
            "preprocess": self.chain.report(),
            "representation": self.representation.report() if not self.stages.checkpoint else {},
            "learner": {"name": self.model.registry_name, **self.model.report()},
        }
        if generated.channels:
            shown = self._in_dataset_units(reference_set.with_label(label))
            channel_scores = score_channels(self.metrics, generated, list(shown))
            metrics["reproduction"].update(channel_scores)
            metrics["metric_units"].update(
                {name: METRICS.get(name).unit for name in channel_scores}
            )
        trajectories = {
            "demos": self._in_units(train, n_points),
            "demo_labels": np.array([str(d.label) for d in train]),
            "reference": references,
            "generated": generated.positions,
            "generated_times": generated.times,
            **channel_arrays("generated", generated),
        }
        if self.model.draws_samples:
            drawn = self.model.sample(label, SAMPLES_SHOWN, n_points, seed=0)
            trajectories["samples"] = np.stack([self.chain.inverse(s) for s in drawn])
        final = generated
        if self.generaliser.active:
            final = self._run_generaliser(generated, metrics, trajectories)
        if self.robot.active:
            log.info("robot %s: executing the trajectory", self.robot.registry_name)
            execution = self.robot.execute(final)
            trajectories["commanded"] = execution.commanded
            trajectories["executed"] = execution.executed
            trajectories["executed_times"] = execution.times
            if execution.joints is not None:
                trajectories["executed_joints"] = execution.joints
                trajectories["joint_names"] = np.array(execution.joint_names or [], dtype=str)
            metrics["robot"] = {"name": self.robot.registry_name, **execution.info}
            metrics["robot"].update(self.robot.score_against(final, execution, references))
            if self.placement:
                metrics["robot"]["placement"] = self.placement
            self.execution = self.robot.last_execution = execution
            trajectories.update(self._robot_paths_in_units(execution, generated.n_dims))
        return RunResult(
            self.output_dir,
            metrics,
            trajectories,
            label,
            config=self.cfg,
            learner=self.model,
            chain=self.chain,
            raw=self.train_raw,
            preprocessing=self.chain.figure_data(),
            plugins=self.plugins,
            objective=objective_value(self.cfg, metrics),
        )

    def _robot_paths_in_units(self, execution: Execution, n_dims: int) -> dict[str, np.ndarray]:
        """The robot's commanded and executed paths, and for an online run the goal it
        followed, in the dataset's frame and units (``*_in_units``), where the robot has that
        map: the figures draw them beside the demonstrations."""
        paths = {"commanded": execution.commanded, "executed": execution.executed}
        if execution.online is not None:
            paths["goals"] = execution.online.goals
        drawn = {}
        for key, world in paths.items():
            in_units = self.robot.in_dataset_units(world)
            if in_units is not None:
                drawn[f"{key}_in_units"] = in_units[:, :n_dims]
        return drawn

    def _run_generaliser(
        self, generated: Demonstration, metrics: dict[str, Any], trajectories: dict[str, np.ndarray]
    ) -> Demonstration:
        node = self.cfg["generaliser"]
        task = self.task(generated.n_dims)
        log.info(
            "generaliser %s: to start %s, goal %s%s",
            node["name"],
            np.round(task.start, 3).tolist(),
            np.round(task.goal, 3).tolist(),
            " (derived from the demonstrations: task.turn_deg, stretch, shift)"
            if task.derived
            else "",
        )
        demos = self._demos_in_units()
        time_ms, generalised = median_ms(
            lambda: self.generaliser.generalise(generated, task, demos=demos),
            self.stages.timing_repeats,
        )
        if not np.all(np.isfinite(generalised.positions)):
            raise DataError(f"generaliser '{node['name']}' returned NaN or inf")
        metrics["generalisation"] = {
            "name": node["name"],
            **score_generalisation(generalised.positions, generated.positions, task),
            "time_ms": time_ms,
            **self.generaliser.report(),
            "task": task.report(),
        }
        trajectories["generalised"] = generalised.positions
        trajectories.update(channel_arrays("generalised", generalised))
        return generalised
