"""An ordered chain of filters built from a ``preprocess`` config node.

A chain config names its steps in order; each step is a filter name with parameters, or a
step id with a ``name:`` key (to use one filter twice)::

    filters:
      mad: {a: 1.4826, b: 3.0}
      svd_plane: {}
      resample: {n_points: 200}
      normalize: {mode: minmax}

Override from the command line: ``preprocess.filters.mad.b=2.5``, drop a step with
``~preprocess.filters.mad``, append one with ``+preprocess.filters.savgol.window=21``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.errors import CheckpointError, ConfigError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS, RESERVED_KEYS
from lfdkit.types import DemoSet


class FilterChain:
    """Filters applied in order; ``inverse`` undoes them in reverse order."""

    def __init__(self, steps: list[tuple[str, Filter]]) -> None:
        self.steps = steps

    @classmethod
    def from_config(cls, filters: Mapping[str, Any] | None) -> FilterChain:
        steps = []
        for step, params in (filters or {}).items():
            if params is not None and not isinstance(params, Mapping):
                raise ConfigError(
                    f"preprocess step '{step}' = {params!r} must be a mapping of parameters, "
                    f"e.g. preprocess.filters.{step}={{}}"
                )
            params = dict(params or {})
            name = params.pop("name", step)
            for key in RESERVED_KEYS:
                params.pop(key, None)
            steps.append((str(step), FILTERS.build(name, params)))
        return cls(steps)

    def __iter__(self):
        return iter(self.steps)

    def find(self, name: str) -> Filter | None:
        """The first step whose filter is registered as ``name``."""
        return next((f for _, f in self.steps if f.registry_name == name), None)

    def fit_transform(self, demos: DemoSet) -> DemoSet:
        for _, step in self.steps:
            demos = step.fit_transform(demos)
        return demos

    def transform(self, demos: DemoSet, training: bool = False) -> DemoSet:
        """Apply the fitted chain; steps marked ``train_only`` run only when ``training``."""
        for _, step in self.steps:
            if training or not getattr(step, "train_only", False):
                demos = step.transform(demos)
        return demos

    def forward(self, positions: np.ndarray) -> np.ndarray:
        for _, step in self.steps:
            positions = step.forward(positions)
        return positions

    def inverse(self, positions: np.ndarray) -> np.ndarray:
        for _, step in reversed(self.steps):
            positions = step.inverse(positions)
        return positions

    def report(self) -> dict[str, Any]:
        return {name: step.report() for name, step in self.steps if step.report()}

    def save(self, path: Path) -> None:
        arrays = {
            f"{name}/{key}": value
            for name, step in self.steps
            for key, value in step.state().items()
        }
        np.savez(path, **arrays)

    def load(self, path: Path) -> None:
        try:
            with np.load(path, allow_pickle=False) as archive:
                saved = dict(archive)
        except (OSError, ValueError) as err:
            raise CheckpointError(f"cannot read preprocessing state {path}: {err}") from err
        for name, step in self.steps:
            state = {k.split("/", 1)[1]: v for k, v in saved.items() if k.split("/", 1)[0] == name}
            if state:
                step.load_state(state)
