"""A learner base for the baselines: one independent model per label, stored as arrays.

Subclasses say how to fit one label (``_fit_label`` returns a dict of arrays) and how to generate
from it (``_generate_label``); this base handles the labels, timing, checkpoints (``model.npz``
plus ``learner.json`` with the constructor parameters) and the report.
"""

from __future__ import annotations

import json
import time
from abc import abstractmethod
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.errors import CheckpointError, ConfigError, DataError
from lfdkit.learners.base import Learner
from lfdkit.types import Demonstration, DemoSet


def library_version(distribution: str) -> str:
    """``"<distribution> <version>"`` of an installed package, e.g. ``"gmr 2.0.3"``."""
    try:
        return f"{distribution} {version(distribution)}"
    except PackageNotFoundError:
        return f"{distribution} (version unknown)"


class PerLabelLearner(Learner):
    """Fits each label's demonstrations separately; ``generate`` draws from one label's model."""

    #: Distribution whose version :meth:`report` records.
    library: str = ""

    def __init__(self) -> None:
        self._states: dict[str | None, dict[str, np.ndarray]] = {}
        self._units = "unit"
        self._fit_time_s: float | None = None  # None when loaded from a checkpoint

    @abstractmethod
    def params(self) -> dict[str, Any]:
        """Constructor keyword arguments, written to the checkpoint."""

    @abstractmethod
    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        """Model arrays for the demonstrations of one label (processed space)."""

    @abstractmethod
    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        """``(n_points, n_dims)`` positions from one label's model."""

    def fit(self, demos: DemoSet) -> PerLabelLearner:
        started = time.perf_counter()
        states = {}
        for label in demos.labels:
            chosen = demos.with_label(label)
            state = self._fit_label(chosen)
            state["duration"] = np.mean([d.times[-1] - d.times[0] for d in chosen])
            state["n_points"] = np.array(int(np.median([d.n_points for d in chosen])))
            states[label] = state
        self._states, self._units = states, demos.units
        self._fit_time_s = time.perf_counter() - started
        return self

    @property
    def labels(self) -> list[str | None]:
        return list(self._states)

    def _state(self, label: str | None) -> tuple[str | None, dict[str, np.ndarray]]:
        if not self._states:
            raise DataError(f"learner '{self.registry_name}' has not been fitted; call fit first")
        if label is None:
            label = self.labels[0]
        if label not in self._states:
            raise ConfigError(
                f"learner '{self.registry_name}' has not learnt label {label!r}; "
                f"labels learnt: {self.labels}"
            )
        return label, self._states[label]

    def generate(self, label: str | None = None, n_points: int | None = None) -> Demonstration:
        """The model's trajectory for ``label``, ``n_points`` long (default: as trained)."""
        label, state = self._state(label)
        n_points = int(state["n_points"]) if n_points is None else int(n_points)
        if n_points < 2:
            raise DataError(f"n_points must be at least 2, got {n_points}")
        positions = self._generate_label(state, n_points)
        times = np.linspace(0.0, float(state["duration"]), n_points)
        return Demonstration(positions, times, label, self._units, f"{self.registry_name}:{label}")

    def save(self, path: Path) -> None:
        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        arrays = {
            f"{index}.{key}": value
            for index, state in enumerate(self._states.values())
            for key, value in state.items()
        }
        np.savez(path / "model.npz", **arrays)
        meta = {
            "learner": self.registry_name,
            "params": self.params(),
            "labels": self.labels,
            "units": self._units,
            "library": library_version(self.library),
        }
        (path / "learner.json").write_text(json.dumps(meta, indent=2))

    @classmethod
    def load(cls, path: Path) -> PerLabelLearner:
        path = Path(path)
        try:
            meta = json.loads((path / "learner.json").read_text())
            with np.load(path / "model.npz") as stored:
                arrays = {key: stored[key] for key in stored.files}
        except (OSError, ValueError, KeyError) as err:
            raise CheckpointError(f"cannot read a learner checkpoint in {path}: {err}") from err
        if meta.get("learner") != cls.registry_name:
            raise CheckpointError(
                f"checkpoint {path} holds learner '{meta.get('learner')}', not "
                f"'{cls.registry_name}'; load it with learner={meta.get('learner')}"
            )
        learner = cls(**meta["params"])
        for index, label in enumerate(meta["labels"]):
            prefix = f"{index}."
            learner._states[label] = {
                key[len(prefix) :]: value for key, value in arrays.items() if key.startswith(prefix)
            }
        learner._units = meta["units"]
        return learner

    def report(self) -> dict[str, Any]:
        report: dict[str, Any] = {"library": library_version(self.library)}
        if self._fit_time_s is not None:
            report["fit_time_s"] = self._fit_time_s
        return {**report, "n_labels": len(self._states)}
