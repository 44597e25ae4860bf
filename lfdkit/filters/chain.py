"""An ordered chain of filters built from a ``preprocess`` config node.

A chain config names its steps in order; each step is a filter name with parameters, or a
step id with a ``name:`` key (to use one filter twice)::

    filters:
      mad: {a: 1.4826, b: 3.0}
      svd_plane: {}
      resample: {n_points: 200}
      normalize: {mode: minmax}

A step may carry ``dims: [3]``: it runs only when its input has one of those dimensions and
is left out of the chain otherwise (``preprocess=auto``: the SVD plane step runs on 3-D
recordings, not on 2-D drawings). Which steps ran is fixed when the chain is fitted and saved
with its state.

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
#: A step's key (beside its filter's parameters) naming the input dimensions it runs on.
DIMS_KEY = "dims"


def _dims(step: str, value: Any) -> tuple[int, ...] | None:
    if value is None:
        return None
    values = [value] if isinstance(value, int) else value
    if (
        isinstance(values, (str, bytes, Mapping))
        or not hasattr(values, "__iter__")
        or not (values := list(values))
        or not all(isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 64 for v in values)
    ):
        raise ConfigError(
            f"preprocess step '{step}': dims must be a list of dimensions (1-64) the step runs "
            f"on, e.g. preprocess.filters.{step}.dims=[3], got {value!r}"
        )
    return tuple(values)


class FilterChain:
    """Filters applied in order; ``inverse`` undoes them in reverse order."""

    def __init__(
        self,
        steps: list[tuple[str, Filter]],
        dims: Mapping[str, tuple[int, ...] | None] | None = None,
    ) -> None:
        #: The steps that run: every configured step until :meth:`fit_transform` leaves out
        #: those whose ``dims`` do not hold their input's dimension.
        self.steps = steps
        self.configured = list(steps)
        self.dims = dict(dims or {})
        #: ``(step, input dimension)`` of every step left out by the last fit.
        self.skipped: list[tuple[str, int]] = []

    @classmethod
    def from_config(cls, filters: Mapping[str, Any] | None) -> FilterChain:
        steps, dims = [], {}
        for step, params in (filters or {}).items():
            if params is not None and not isinstance(params, Mapping):
                raise ConfigError(
                    f"preprocess step '{step}' = {params!r} must be a mapping of parameters, "
                    f"e.g. preprocess.filters.{step}={{}}"
                )
            params = dict(params or {})
            name = params.pop("name", step)
            dims[str(step)] = _dims(str(step), params.pop(DIMS_KEY, None))
            for key in RESERVED_KEYS:
                params.pop(key, None)
            steps.append((str(step), FILTERS.build(name, params)))
        return cls(steps, dims)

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
        """Fit every step on the output of the one before; a step whose ``dims`` do not hold
        its input's dimension is left out (:attr:`skipped`)."""
        running, self.skipped = [], []
        for name, step in self.configured:
            allowed = self.dims.get(name)
            if allowed is not None and demos.n_dims not in allowed:
                self.skipped.append((name, demos.n_dims))
                continue
            demos = step.fit_transform(demos)
            running.append((name, step))
        self.steps = running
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

    def figure_data(self) -> dict[str, Any]:
        """What the steps give the run's figures (:meth:`Filter.figure_data`), merged in chain
        order; ``clipped`` only from the first step, the one that saw the points as loaded."""
        data: dict[str, Any] = {}
        for index, (_, step) in enumerate(self.steps):
            for kind, value in step.figure_data().items():
                if kind == "clipped" and index > 0:
                    continue
                data.setdefault(kind, value)
        return data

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
            # A fit may have left out steps with dims: the saved chain is then the configured
            # one without some of those.
            ran = [
                (name, step)
                for name, step in self.configured
                if f"{name}:{step.registry_name}" in steps.tolist()
            ]
            left_out = {name for name, _ in self.configured} - {name for name, _ in ran}
            if [f"{n}:{s.registry_name}" for n, s in ran] != steps.tolist() or any(
                self.dims.get(name) is None for name in left_out
            ):
                raise CheckpointError(
                    f"preprocessing state {path} was written by the chain {steps.tolist()}; "
                    f"{mismatch}"
                )
            self.steps = ran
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
