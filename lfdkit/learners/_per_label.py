"""A learner base for the baselines: one independent model per label, stored as arrays.

Subclasses say how to fit one label (``_fit_label`` returns a dict of arrays) and how to generate
from it (``_generate_label``); this base handles the labels, timing, checkpoints (``model.npz``
plus ``learner.json`` with the constructor parameters) and the report. The checkpoint helpers
(:func:`read_meta`, :func:`read_arrays`, :func:`check_params`) serve the ``mean`` learner too:
a truncated, incomplete or foreign checkpoint raises :class:`CheckpointError` naming the file.
"""

from __future__ import annotations

import json
import time
from abc import abstractmethod
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.archive import read_npz
from lfdkit.atomic import atomic_path, write_text
from lfdkit.errors import CheckpointError, ConfigError, DataError
from lfdkit.learners.base import Learner
from lfdkit.types import Demonstration, DemoSet


def library_version(distribution: str) -> str:
    """``"<distribution> <version>"`` of an installed package, e.g. ``"gmr 2.0.3"``."""
    try:
        return f"{distribution} {version(distribution)}"
    except PackageNotFoundError:
        return f"{distribution} (version unknown)"


META_FILE = "learner.json"
RETRAIN = "re-run the training run that wrote it, or train anew without learner.checkpoint"


def read_meta(
    path: Path, learner: str, required: dict[str, type | tuple[type, ...]]
) -> dict[str, Any]:
    """``learner.json`` of the checkpoint folder ``path``, written by learner ``learner``.

    Args:
        required: keys the file must hold and their JSON types.

    Raises:
        CheckpointError: naming the folder or file, when the folder or file is missing, the
            file is not JSON, was written by another learner or lacks a key.
    """
    path = Path(path)
    meta_file = path / META_FILE
    if not path.is_dir():
        raise CheckpointError(
            f"checkpoint folder {path} does not exist; point learner.checkpoint at the "
            "learner/ folder of a finished run (outputs/<run>/learner)"
        )
    if not meta_file.is_file():
        nested = path / "learner" / META_FILE
        hint = (
            f"did you mean {nested.parent}?"
            if nested.is_file()
            else "point learner.checkpoint at the learner/ folder of a finished run "
            "(outputs/<run>/learner)"
        )
        raise CheckpointError(f"checkpoint file {meta_file} is missing; {hint}")
    try:
        meta = json.loads(meta_file.read_text())
    except (OSError, ValueError) as err:
        raise CheckpointError(
            f"checkpoint file {meta_file} cannot be read ({type(err).__name__}: {err}); it is "
            f"truncated or corrupt: {RETRAIN}"
        ) from err
    if not isinstance(meta, dict) or "learner" not in meta:
        raise CheckpointError(
            f"{meta_file} is not an lfdkit learner checkpoint (no 'learner' entry); {RETRAIN}"
        )
    if meta["learner"] != learner:
        raise CheckpointError(
            f"checkpoint {path} holds learner '{meta['learner']}', not '{learner}'; load it "
            f"with learner={meta['learner']} learner.checkpoint={path}"
        )
    for key, kind in required.items():
        if not isinstance(meta.get(key), kind):
            found = f"has {key} = {meta[key]!r}" if key in meta else f"lacks '{key}'"
            raise CheckpointError(
                f"checkpoint file {meta_file} {found}, unlike what '{learner}' writes; the file "
                f"is corrupt or from another lfdkit version: {RETRAIN}"
            )
    labels = meta.get("labels", [])
    if not isinstance(labels, list) or not all(x is None or isinstance(x, str) for x in labels):
        raise CheckpointError(
            f"checkpoint file {meta_file} has labels = {labels!r}, not a list of class names; "
            f"{RETRAIN}"
        )
    return meta


def read_arrays(file: Path) -> dict[str, np.ndarray]:
    """Every array of the checkpoint archive ``file`` (``.npz``), or a CheckpointError."""
    incomplete = "the folder is incomplete (copy the whole learner/ folder)"
    arrays = read_npz(file, "checkpoint file", incomplete, RETRAIN)
    for key, value in arrays.items():
        if not np.issubdtype(value.dtype, np.number) or not np.all(np.isfinite(value)):
            raise CheckpointError(
                f"checkpoint file {file} has array '{key}' with non-numeric, NaN or inf values; "
                f"{RETRAIN}"
            )
    return arrays


def check_params(
    learner: str,
    saved: dict[str, Any],
    wanted: dict[str, Any],
    keys: Sequence[str],
    path: Path,
) -> None:
    """Raise CheckpointError if a config (``wanted``) asks for other ``keys`` than a checkpoint
    in ``path`` was trained with (``saved``); keys the config does not give are not checked."""
    changed = [
        f"{key}={saved.get(key)!r} there, {wanted[key]!r} here"
        for key in keys
        if key in wanted and wanted[key] != saved.get(key)
    ]
    if changed:
        raise CheckpointError(
            f"the '{learner}' learner in {path} was trained with other settings: "
            f"{'; '.join(changed)}. Set them to the checkpoint's values (its {META_FILE} lists "
            "them) or train a new model (drop learner.checkpoint)"
        )


class PerLabelLearner(Learner):
    """Fits each label's demonstrations separately; ``generate`` draws from one label's model."""

    #: Distribution whose version :meth:`report` records.
    library: str = ""
    #: Arrays :meth:`_fit_label` returns, which a checkpoint must hold for every label.
    state_keys: tuple[str, ...] = ()
    #: Parameters that shape the model, which a config loading a checkpoint must not change.
    architecture: tuple[str, ...] = ()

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
        with atomic_path(path / "model.npz") as tmp:
            np.savez(tmp, **arrays)
        meta = {
            "learner": self.registry_name,
            "params": self.params(),
            "labels": self.labels,
            "units": self._units,
            "library": library_version(self.library),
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
        check_params(self.registry_name, self.params(), params, self.architecture, path)

    def report(self) -> dict[str, Any]:
        report: dict[str, Any] = {"library": library_version(self.library)}
        if self._fit_time_s is not None:
            report["fit_time_s"] = self._fit_time_s
        return {**report, "n_labels": len(self._states)}
