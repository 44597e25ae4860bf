"""A learner base for the baselines: one independent model per label, stored as arrays.

Subclasses say how to fit one label (``_fit_label`` returns a dict of arrays) and how to generate
from it (``_generate_label``); this base handles the labels, timing, checkpoints (``model.npz``
plus ``learner.json`` with the constructor parameters, read by :mod:`lfdkit.checkpoints`) and the
report.
"""

from __future__ import annotations

import functools
import json
from abc import abstractmethod
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.atomic import atomic_path, write_text
from lfdkit.budget import progress
from lfdkit.checkpoints import (
    META_FILE,
    RETRAIN,
    check_params,
    library_version,
    read_arrays,
    read_meta,
)
from lfdkit.errors import CheckpointError, ConfigError, DataError
from lfdkit.learners.base import Learner
from lfdkit.types import Demonstration, DemoSet


@functools.lru_cache(maxsize=64)
def uniform_times(duration: float, n_points: int) -> np.ndarray:
    """``(n_points,)`` time stamps from 0 to ``duration`` seconds, read-only and kept: making
    them costs a generate() call on a control loop as much as the rest of it."""
    times = np.linspace(0.0, duration, n_points)
    times.flags.writeable = False
    return times


class PerLabelLearner(Learner):
    """Fits each label's demonstrations separately; ``generate`` draws from one label's model."""

    #: Distribution whose version :meth:`report` records ("": lfdkit's own code).
    library: str = ""
    #: Arrays :meth:`_fit_label` returns, which a checkpoint must hold for every label.
    state_keys: tuple[str, ...] = ()
    #: Parameters that shape the model, which a config loading a checkpoint must not change.
    architecture: tuple[str, ...] = ()
    #: True where lfdkit's own code computes :meth:`_generate_label`'s positions from checked
    #: arrays (finite float64, within the bounds of :class:`Demonstration`), so that
    #: :meth:`generate` need not check them again; a library's output is checked.
    own_positions: bool = False

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self._states: dict[str | None, dict[str, np.ndarray]] = {}
        self._units = "unit"

    @abstractmethod
    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        """Model arrays for the demonstrations of one label (processed space)."""

    @abstractmethod
    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        """``(n_points, n_dims)`` positions from one label's model."""

    def fit(self, demos: DemoSet) -> PerLabelLearner:
        states = {}
        labels: Any = demos.labels
        if getattr(self.config, "progress", False) and len(labels) > 1:
            labels = progress(labels, len(labels), self.registry_name, "class")
        for label in labels:
            chosen = demos.with_label(label)
            state = self._fit_label(chosen)
            state["duration"] = np.mean([d.times[-1] - d.times[0] for d in chosen])
            # samples generate() gives by default: the subclass's own, else the demos' median
            state.setdefault("n_points", np.array(int(np.median([d.n_points for d in chosen]))))
            states[label] = state
        self._states, self._units = states, demos.units
        return self

    @property
    def labels(self) -> list[str | None]:
        return list(self._states)

    def _state(self, label: str | None) -> tuple[str | None, dict[str, np.ndarray]]:
        label = self.resolve_label(label)
        return label, self._states[label]

    def generate(self, label: str | None = None, n_points: int | None = None) -> Demonstration:
        """The model's trajectory for ``label``, ``n_points`` long (default: as trained)."""
        label, state = self._state(label)
        n_points = int(state["n_points"]) if n_points is None else int(n_points)
        if n_points < 2:
            raise DataError(f"n_points must be at least 2, got {n_points}")
        positions = self._generate_label(state, n_points)
        times = uniform_times(float(state["duration"]), n_points)
        build = Demonstration.trusted if self.own_positions else Demonstration
        return build(positions, times, label, self._units, f"{self.registry_name}:{label}")

    def save(self, path: Path) -> None:
        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        arrays = {
            f"{index}.{key}": value
            for index, state in enumerate(self._states.values())
            for key, value in state.items()
        }
        with atomic_path(path / "model.npz") as tmp:
            np.savez(tmp, **arrays)
        meta = {
            "learner": self.registry_name,
            "params": self.params,
            "labels": self.labels,
            "units": self._units,
            "library": library_version(self.library) if self.library else None,
        }
        write_text(path / "learner.json", json.dumps(meta, indent=2))

    @classmethod
    def load(cls, path: Path) -> PerLabelLearner:
        """Read a checkpoint folder; CheckpointError naming the file if it cannot be used."""
        path = Path(path)
        meta = read_meta(path, cls.registry_name, {"params": dict, "labels": list, "units": str})
        model_file = path / "model.npz"
        arrays = read_arrays(model_file)
        try:
            learner = cls(**meta["params"])
        except (TypeError, ConfigError) as err:
            raise CheckpointError(
                f"checkpoint file {path / META_FILE} has parameters {meta['params']} that "
                f"'{cls.registry_name}' does not accept ({err}); {RETRAIN}"
            ) from err
        for index, label in enumerate(meta["labels"]):
            prefix = f"{index}."
            state = {
                key[len(prefix) :]: value for key, value in arrays.items() if key.startswith(prefix)
            }
            missing = [k for k in (*cls.state_keys, "duration", "n_points") if k not in state]
            if missing:
                raise CheckpointError(
                    f"checkpoint file {model_file} has no array(s) "
                    f"{[prefix + k for k in missing]} for class {label!r}; it is incomplete or "
                    f"from another learner: {RETRAIN}"
                )
            learner._states[label] = state
        learner._units = meta["units"]
        return learner

    def check_compatible(self, params: dict[str, Any], path: Path) -> None:
        """Raise CheckpointError if ``params`` (a config's learner node) change a parameter of
        :attr:`architecture` that this learner, loaded from ``path``, was trained with."""
        check_params(self.registry_name, self.params, params, self.architecture, path)

    def report(self) -> dict[str, Any]:
        report: dict[str, Any] = {"library": library_version(self.library)} if self.library else {}
        return {**report, "n_labels": len(self._states)}
