"""Building a run's stages from its config: every plugin, and the top-level settings checked.

:func:`build_stages` is the one place where a config turns into objects: the dataset, the
filter chain, the representation, the learner (or its class, when a checkpoint will be loaded),
the generaliser, the robot and the metrics, and the run settings (seed, split, timing repeats,
task), each checked where it enters with a one-line :class:`~lfdkit.errors.ConfigError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lfdkit.config import plugin_entries, plugin_params
from lfdkit.datasets.base import Dataset
from lfdkit.discovery import load_plugins
from lfdkit.errors import ConfigError
from lfdkit.filters.chain import FilterChain
from lfdkit.generalisers.base import Generaliser
from lfdkit.learners.base import Learner
from lfdkit.metrics.base import Metric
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
from lfdkit.report import figure_mode
from lfdkit.representations.base import Representation
from lfdkit.robots.base import Robot
from lfdkit.task import is_set, task_settings

#: More timed calls than this would only make a run slow: the median has long settled.
MAX_TIMING_REPEATS = 10_000


@dataclass
class Stages:
    """A run's plugins and settings, built from its config by :func:`build_stages`.

    Attributes:
        learner: the learner to fit; ``None`` when ``checkpoint`` names one to load instead
            (with ``learner_cls.load``).
        checkpoint: ``checkpoint.load`` (a learner folder to load) or ``None``.
        resume: ``checkpoint.resume``: ``False``, ``True`` (find the run) or a path.
        task: the ``task:`` node, checked and with its defaults (:mod:`lfdkit.task`).
    """

    dataset: Dataset
    chain: FilterChain
    representation: Representation
    learner_cls: type[Learner]
    learner: Learner | None
    generaliser: Generaliser
    robot: Robot
    metrics: dict[str, Metric]
    seed: int
    n_test: int
    timing_repeats: int
    checkpoint: str | None
    resume: bool | str
    task: dict[str, Any]


def int_setting(value: Any, key: str, minimum: int, maximum: int = MAX_INT) -> int:
    """A top-level integer setting, checked where it enters."""
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value <= maximum:
        raise ConfigError(f"{key} = {value!r} should be an integer in [{minimum}, {maximum}]")
    return value


#: The keys of the ``checkpoint:`` node by the learner keys that held them in run dirs written
#: before they moved there (``checkpoint.load``, ``checkpoint.resume``).
CHECKPOINT_KEYS = {"load": "checkpoint", "resume": "resume"}


def checkpoint_settings(cfg: dict[str, Any]) -> tuple[str | None, bool | str]:
    """``(checkpoint.load, checkpoint.resume)`` of the plain config ``cfg``, checked. A run
    dir's config written when they were learner keys has them moved into ``checkpoint:``
    (``cfg`` is changed), so that it builds as it did."""
    node = cfg.get("checkpoint") or {}
    if not isinstance(node, dict) or set(node) - set(CHECKPOINT_KEYS):
        raise ConfigError(
            f"checkpoint = {node!r} should be a mapping with the keys {list(CHECKPOINT_KEYS)} "
            "(checkpoint.load=PATH, checkpoint.resume=true)"
        )
    learner = cfg.get("learner")
    for key, old in CHECKPOINT_KEYS.items():
        if isinstance(learner, dict) and old in learner:
            value = learner.pop(old)
            node = {key: value, **node}
    cfg["checkpoint"] = node
    load, resume = node.get("load"), node.get("resume") or False
    if resume and load:
        raise ConfigError(
            "checkpoint.load loads a finished learner and checkpoint.resume continues a "
            "training: set only one"
        )
    if load is not None and not isinstance(load, str):
        raise ConfigError(f"checkpoint.load = {load!r} should be the path of a learner folder")
    if not isinstance(resume, (bool, str)):
        raise ConfigError(
            f"checkpoint.resume = {resume!r} should be true, false or a path to a run dir "
            "or a checkpoint file"
        )
    return load, resume


def build_stages(cfg: dict[str, Any]) -> Stages:
    """Every stage of the run ``cfg`` (a plain, resolved config), after importing the plugins
    it lists."""
    load_plugins(plugin_entries(cfg))
    c = cfg
    seed = int_setting(c.get("seed", 0), "seed", 0, MAX_SEED)
    split = c.get("split") or {}
    if not isinstance(split, dict):
        raise ConfigError(f"split = {split!r} should be a mapping such as {{n_test: 2}}")
    n_test = int_setting(split.get("n_test", 0), "split.n_test", 0)
    timing_repeats = int_setting(
        c.get("timing_repeats", 20), "timing_repeats", 1, MAX_TIMING_REPEATS
    )
    dataset = DATASETS.build(*plugin_params("dataset", c["dataset"]))
    chain = FilterChain.from_config((c.get("preprocess") or {}).get("filters"))
    representation = REPRESENTATIONS.build(*plugin_params("representation", c["representation"]))
    checkpoint, resume = checkpoint_settings(c)
    learner_name, learner_params = plugin_params("learner", c["learner"])
    learner_cls = LEARNERS.get(learner_name)
    learner = None if checkpoint else LEARNERS.build(learner_name, learner_params)
    generaliser = GENERALISERS.build(*plugin_params("generaliser", c["generaliser"]))
    task = task_settings(c.get("task"))
    if not generaliser.active and is_set(task):
        raise ConfigError(
            "task.start / task.goal / task.via_points are set but generaliser=none ignores "
            "them; add generaliser=affine (or dmp, promp), or drop the task points"
        )
    robot = ROBOTS.build(*plugin_params("robot", c["robot"]))
    metric_names = c.get("metrics") or []
    metric_names = [metric_names] if isinstance(metric_names, str) else metric_names
    if not isinstance(metric_names, list) or not all(isinstance(m, str) for m in metric_names):
        raise ConfigError(f"metrics = {metric_names!r} should be a list of metric names")
    if not isinstance(c.get("objective") or "", str):
        raise ConfigError(f"objective = {c['objective']!r} should be a dotted metric name")
    figure_mode(c)  # report.figures: a bad value stops the run before anything loads
    metrics = {name: METRICS.build(name) for name in metric_names}
    return Stages(  # in the order of its fields
        *(dataset, chain, representation, learner_cls, learner, generaliser, robot, metrics),
        *(seed, n_test, timing_repeats, checkpoint, resume, task),
    )
