"""Learner interface: learn from demonstrations, generate trajectories."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.errors import ConfigError, DataError
from lfdkit.plugin import Plugin
from lfdkit.schema import Config, param
from lfdkit.types import Demonstration, DemoSet


@dataclass(frozen=True)
class LearnerConfig(Config):
    """What every built-in learner takes, so that one override holds for a sweep over
    learners (``lfdkit -m experiment=table1 learner.progress=false``)."""

    progress: bool = param(
        True,
        "show a progress bar while fitting (the GAN's epochs, a per-class learner's classes), "
        "on a terminal once fitting has taken 2 s",
        resumable=True,
    )


class Learner(Plugin, ABC):
    """Learns one or several motion classes (labels) in the preprocessed space.

    ``fit`` sees the training set produced by the representation; ``generate`` returns a
    trajectory of the same space and dimensionality (the pipeline maps it back to dataset units).
    ``save``/``load`` write and read a checkpoint folder that holds all that ``generate`` needs.
    """

    #: Whether :meth:`resume_from` can continue an interrupted training (the GAN's).
    resumable: bool = False

    @abstractmethod
    def fit(self, demos: DemoSet) -> Learner:
        """Learn from the training demonstrations."""

    @abstractmethod
    def generate(self, label: str | None = None, n_points: int | None = None) -> Demonstration:
        """One trajectory of class ``label`` (``None``: the only or first class learnt)."""

    def sample(
        self, label: str | None = None, n: int = 1, n_points: int | None = None, seed: int = 0
    ) -> np.ndarray:
        """``n`` trajectories ``(n, n_points, n_dims)`` of class ``label`` drawn from what the
        learner learnt (the same ``seed``, the same draws). Learners with a distribution over
        trajectories (the GAN with latent noise, ProMP) draw distinct ones; the default, for
        deterministic learners, repeats :meth:`generate`."""
        if n < 1:
            raise DataError(f"learner '{self.registry_name}': sample needs n >= 1, got {n}")
        positions = self.generate(label, n_points).positions
        return np.repeat(positions[None], n, axis=0)

    @property
    def draws_samples(self) -> bool:
        """Whether :meth:`sample` draws distinct trajectories (a distribution was learnt), not
        :meth:`generate` repeated. The report then shows a few of them."""
        return False

    @property
    def params(self) -> dict[str, Any]:
        """The parameters as a plain dict (the config's fields): what a checkpoint records and
        a resumed or loaded run is compared with."""
        return self.config.to_dict()

    @property
    @abstractmethod
    def labels(self) -> list[str | None]:
        """The classes this learner can generate."""

    @abstractmethod
    def save(self, path: Path) -> None:
        """Write a checkpoint into the folder ``path`` (created if missing)."""

    @classmethod
    @abstractmethod
    def load(cls, path: Path) -> Learner:
        """Read a checkpoint written by :meth:`save`."""

    def resolve_label(self, label: str | None) -> str | None:
        """``label`` if this learner learnt it (``None``: the first class learnt).

        Raises:
            DataError: the learner has not been fitted or loaded.
            ConfigError: ``label`` was not learnt; the message lists the classes that were.
        """
        labels = self.labels
        if not labels:
            raise DataError(
                f"learner '{self.registry_name}' has not been fitted; call fit or load a checkpoint"
            )
        if label is None:
            return labels[0]
        if label not in labels:
            raise ConfigError(
                f"learner '{self.registry_name}' has not learnt label {label!r}; labels learnt: "
                f"{labels}"
            )
        return label

    def resume_from(self, path: Path | str) -> None:
        """Make the next :meth:`fit` continue an interrupted training from ``path`` (a run dir
        or a training checkpoint). Only learners that train in steps can; the default says so.
        """
        raise ConfigError(
            f"learner '{self.registry_name}' fits in one step and cannot resume; drop "
            "checkpoint.resume"
        )

    def check_compatible(self, params: dict[str, Any], path: Path) -> None:
        """Raise :class:`~lfdkit.errors.CheckpointError` if this learner, loaded from ``path``,
        is not what ``params`` (the run config's learner node) describe, e.g. other network
        sizes. The default checks nothing."""
        return None

    def report(self) -> dict[str, Any]:
        """Scalars for ``metrics.json`` under ``learner`` (training time, epochs, ...)."""
        return {}
