"""The ``mean`` learner: the time-aligned mean of the demonstrations of each class.

This is the reference every learner must beat: it reproduces the average motion, but keeps
all the noise the demonstrations share and has no generalisation of its own.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lfdkit.errors import CheckpointError, ConfigError
from lfdkit.filters.resample import resample_demo
from lfdkit.learners.base import Learner
from lfdkit.registry import LEARNERS
from lfdkit.types import Demonstration, DemoSet


@LEARNERS.register("mean")
class MeanLearner(Learner):
    """Args: n_points: samples of the learnt mean (``None``: those of the first demo)."""

    def __init__(self, n_points: int | None = None) -> None:
        if n_points is not None and n_points < 2:
            raise ConfigError(f"learner 'mean': n_points must be >= 2, got {n_points}")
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
        np.savez(path / "means.npz", **{f"class_{i}": m for i, m in enumerate(self.means.values())})
        meta = {
            "learner": "mean",
            "labels": [None if k is None else k for k in self.means],
            "durations": list(self.durations.values()),
            "units": self.units,
            "n_points": self.n_points,
        }
        (path / "learner.json").write_text(json.dumps(meta, indent=2))

    @classmethod
    def load(cls, path: Path) -> MeanLearner:
        path = Path(path)
        try:
            meta = json.loads((path / "learner.json").read_text())
            with np.load(path / "means.npz", allow_pickle=False) as archive:
                means = [archive[f"class_{i}"] for i in range(len(meta["labels"]))]
        except (OSError, KeyError, ValueError) as err:
            raise CheckpointError(f"cannot load a 'mean' learner from {path}: {err}") from err
        if meta.get("learner") != "mean":
            raise CheckpointError(f"{path} holds a '{meta.get('learner')}' learner, not 'mean'")
        learner = cls(meta["n_points"])
        learner.units = meta["units"]
        learner.means = dict(zip(meta["labels"], means, strict=True))
        learner.durations = dict(zip(meta["labels"], meta["durations"], strict=True))
        return learner
