"""The ``mean`` learner: the time-aligned mean of the demonstrations of each class.

This is the reference every learner must beat: it reproduces the average motion, but keeps
all the noise the demonstrations share and has no generalisation of its own.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.atomic import atomic_path, write_text
from lfdkit.budget import check_memory, trajectory_bytes
from lfdkit.errors import CheckpointError, ConfigError
from lfdkit.filters.resample import resample_demo
from lfdkit.learners._per_label import META_FILE, RETRAIN, check_params, read_arrays, read_meta
from lfdkit.learners.base import Learner
from lfdkit.registry import LEARNERS
from lfdkit.types import Demonstration, DemoSet


@LEARNERS.register("mean")
class MeanLearner(Learner):
    """Args: n_points: samples of the learnt mean (``None``: those of the first demo)."""

    def __init__(self, n_points: int | None = None) -> None:
        if n_points is not None and n_points < 2:
            raise ConfigError(f"learner 'mean': n_points must be >= 2, got {n_points}")
        check_memory(trajectory_bytes(n_points or 2), "learner 'mean'", "lower learner.n_points")
        self.n_points = n_points
        self.means: dict[str | None, np.ndarray] = {}
        self.durations: dict[str | None, float] = {}
        self.units = "unit"

    def fit(self, demos: DemoSet) -> MeanLearner:
        n = self.n_points or demos[0].n_points
        self.units = demos.units
        for label in demos.labels:
            chosen = demos.with_label(label)
            aligned = np.stack([resample_demo(d, n).positions for d in chosen])
            self.means[label] = aligned.mean(axis=0)
            self.durations[label] = float(np.mean([d.times[-1] - d.times[0] for d in chosen]))
        return self

    @property
    def labels(self) -> list[str | None]:
        return list(self.means)

    def _check_label(self, label: str | None) -> str | None:
        if not self.means:
            raise RuntimeError("learner 'mean' has not been fitted")
        if label is None:
            return self.labels[0]
        if label not in self.means:
            raise ConfigError(f"learner 'mean' has no class {label!r}; it learnt {self.labels}")
        return label

    def generate(self, label: str | None = None, n_points: int | None = None) -> Demonstration:
        label = self._check_label(label)
        mean = self.means[label]
        demo = Demonstration.from_positions(
            mean, self.durations[label], label=label, units=self.units
        )
        return demo if n_points in (None, len(mean)) else resample_demo(demo, n_points)

    def save(self, path: Path) -> None:
        path.mkdir(parents=True, exist_ok=True)
        with atomic_path(path / "means.npz") as tmp:
            np.savez(tmp, **{f"class_{i}": m for i, m in enumerate(self.means.values())})
        meta = {
            "learner": "mean",
            "labels": [None if k is None else k for k in self.means],
            "durations": list(self.durations.values()),
            "units": self.units,
            "n_points": self.n_points,
        }
        write_text(path / META_FILE, json.dumps(meta, indent=2))

    @classmethod
    def load(cls, path: Path) -> MeanLearner:
        """Read a checkpoint folder; CheckpointError naming the file if it cannot be used."""
        path = Path(path)
        meta = read_meta(
            path,
            "mean",
            {"labels": list, "durations": list, "units": str, "n_points": (int, type(None))},
        )
        means_file = path / "means.npz"
        arrays = read_arrays(means_file)
        labels, durations = meta["labels"], meta["durations"]
        keys = [f"class_{i}" for i in range(len(labels))]
        missing = [key for key in keys if key not in arrays]
        numbers = all(isinstance(d, (int, float)) for d in durations)
        if missing or len(durations) != len(labels) or not numbers:
            raise CheckpointError(
                f"checkpoint {path} is incomplete: {META_FILE} lists {len(labels)} classes and "
                f"{len(durations)} durations, {means_file.name} lacks {missing}; {RETRAIN}"
            )
        means = [arrays[key] for key in keys]
        if any(m.ndim != 2 or len(m) < 2 or m.shape[1] != means[0].shape[1] for m in means):
            raise CheckpointError(
                f"checkpoint file {means_file} holds means of shapes {[m.shape for m in means]}; "
                f"expected (n_points, n_dims) arrays of one n_dims: {RETRAIN}"
            )
        try:
            learner = cls(meta["n_points"])
        except ConfigError as err:
            raise CheckpointError(f"checkpoint file {path / META_FILE}: {err}; {RETRAIN}") from err
        learner.units = meta["units"]
        learner.means = dict(zip(labels, means, strict=True))
        learner.durations = dict(zip(labels, durations, strict=True))
        return learner

    def check_compatible(self, params: dict[str, Any], path: Path) -> None:
        """Raise CheckpointError if ``params`` (a config's learner node) ask for another
        ``n_points`` than this learner, loaded from ``path``, was trained with."""
        check_params("mean", {"n_points": self.n_points}, params, ("n_points",), path)
