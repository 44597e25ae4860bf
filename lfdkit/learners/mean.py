"""The ``mean`` learner: the time-aligned mean of the demonstrations of each class.

This is the reference every learner must beat: it reproduces the average motion, but keeps
all the noise the demonstrations share and has no generalisation of its own. Its checkpoints are
those of every per-label learner (:class:`~lfdkit.learners.per_label.PerLabelLearner`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from lfdkit.budget import check_memory, trajectory_bytes
from lfdkit.filters.resample import resample_demo
from lfdkit.learners.base import LearnerConfig
from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.registry import LEARNERS
from lfdkit.schema import param
from lfdkit.types import DemoSet


@functools.lru_cache(maxsize=64)
def linear_weights(
    n_from: int, n_to: int, n_dims: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(below, above, weight)`` of linear interpolation from ``n_from`` to ``n_to`` samples
    uniform in index (``np.interp``'s): sample ``i`` is ``p[below[i]] + weight[i] * (p[above[i]]
    - p[below[i]])``, with ``weight`` ``(n_to, n_dims)``. Read-only and kept, so that resampling
    is two ``np.take`` and three element-wise operations (numpy's fancy indexing and
    broadcasting would take 4 times as long for a 1000-point trajectory)."""
    position = np.linspace(0.0, n_from - 1.0, n_to)
    below = np.minimum(position.astype(np.intp), n_from - 2)
    above = below + 1
    weight = np.repeat((position - below)[:, None], n_dims, axis=1)
    for array in (below, above, weight):
        array.flags.writeable = False
    return below, above, weight


@dataclass(frozen=True)
class MeanConfig(LearnerConfig):
    n_points: int | None = param(
        None, "samples of the learnt mean (null: those of each class's first demo)", ge=2
    )

    def check(self) -> None:
        check_memory(
            trajectory_bytes(self.n_points or 2), "learner 'mean'", "lower learner.n_points"
        )


@LEARNERS.register("mean", MeanConfig)
class MeanLearner(PerLabelLearner):
    """The pointwise mean of each class (parameters: :class:`MeanConfig`)."""

    config: MeanConfig
    state_keys = ("mean",)
    architecture = ("n_points",)
    own_positions = True  # linear interpolation of the mean of checked demonstrations

    def output_points(self, n_points: int) -> int:
        return self.config.n_points or n_points

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        n_points = self.config.n_points or demos[0].n_points
        aligned = np.stack([resample_demo(d, n_points).positions for d in demos])
        return {"mean": aligned.mean(axis=0), "n_points": np.array(n_points)}

    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        mean = state["mean"]
        if len(mean) == n_points:
            return mean.copy()
        below, above, weight = linear_weights(len(mean), n_points, mean.shape[1])
        positions = np.take(mean, below, axis=0)
        step = np.take(mean, above, axis=0)
        step -= positions
        step *= weight
        positions += step
        return positions
