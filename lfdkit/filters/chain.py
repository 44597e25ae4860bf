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

from lfdkit.archive import read_npz
from lfdkit.atomic import atomic_path
from lfdkit.errors import CheckpointError, ConfigError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS, RESERVED_KEYS
from lfdkit.types import DemoSet

#: Key of the chain's :meth:`FilterChain.signature` in ``preprocess_state.npz``.
STEPS_KEY = "__steps__"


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

    def output_points(self, n_points: int) -> int:
        """Points per trajectory after every step, for inputs of ``n_points``."""
        for _, step in self.steps:
            n_points = step.output_points(n_points)
        return n_points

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
            if training or not step.train_only:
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

    def signature(self) -> list[str]:
        """``"step:filter"`` of every step in order, saved with the state to recognise the chain."""
        return [f"{name}:{step.registry_name}" for name, step in self.steps]

    def save(self, path: Path) -> None:
        """Write the fitted state of every step and the chain's :meth:`signature` to ``path``."""
        arrays = {
            f"{name}/{key}": value
            for name, step in self.steps
            for key, value in step.state().items()
        }
        with atomic_path(path) as tmp:
            np.savez(tmp, **arrays, **{STEPS_KEY: np.array(self.signature(), dtype=str)})

    def load(self, path: Path) -> None:
        """Restore what :meth:`save` wrote; CheckpointError naming ``path`` if it is truncated,
        incomplete or was written by a chain with other steps."""
        path = Path(path)
        again = f"re-run the run that wrote {path.name}"
        saved = read_npz(path, "preprocessing state", "the run directory is incomplete", again)
        steps = saved.pop(STEPS_KEY, None)
        mismatch = (
            f"use the preprocess settings of the run that wrote it (its config.yaml); this "
            f"config's chain is {self.signature()}"
        )
        if steps is not None and steps.tolist() != self.signature():
            raise CheckpointError(
                f"preprocessing state {path} was written by the chain {steps.tolist()}; {mismatch}"
            )
        states: dict[str, dict[str, np.ndarray]] = {name: {} for name, _ in self.steps}
        for stored, value in saved.items():
            name, _, key = stored.partition("/")
            if name not in states or not key:
                raise CheckpointError(
                    f"preprocessing state {path} holds '{stored}', which no step of this chain "
                    f"uses; {mismatch}"
                )
            if not np.issubdtype(value.dtype, np.number) or not np.all(np.isfinite(value)):
                raise CheckpointError(
                    f"preprocessing state {path} has non-numeric, NaN or inf values in '{stored}'; "
                    f"{again}"
                )
            states[name][key] = value
        for name, step in self.steps:
            try:
                step.load_state(states[name])
            except (KeyError, ValueError, TypeError) as err:
                raise CheckpointError(
                    f"preprocessing state {path} lacks what step '{name}' "
                    f"({step.registry_name}) needs ({type(err).__name__}: {err}); it is "
                    f"incomplete or from another chain: {again}"
                ) from err
