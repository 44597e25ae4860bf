"""Orientation outliers replaced by slerp between their neighbours (``quat_outliers``).

Per demonstration that carries orientations (xyzw unit quaternions): the local median
orientation of every sample is taken over a window of ``window`` samples (reflected at the
ends): the window's quaternions are put in the hemisphere of its medoid (the one nearest all
others, ``q`` and ``-q`` being one rotation), their component-wise median is normalised. A
sample more than ``max_deg`` degrees from its local median is an outlier and is replaced by the
slerp, at its time, between the nearest kept samples before and after it (the nearest kept one
at an end). Signs are made continuous afterwards (:class:`~lfdkit.types.Demonstration` does on
load). Positions, gripper and joints pass unchanged; a demonstration without orientations too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.channels import angle_deg, slerp
from lfdkit.errors import DataError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.schema import Config, param
from lfdkit.types import Demonstration, DemoSet


def local_median(quats: np.ndarray, window: int) -> np.ndarray:
    """``(n, 4)`` unit quaternions: each sample's median orientation over ``window`` samples
    centred on it (module docstring)."""
    half = window // 2
    padded = np.pad(quats, ((half, half), (0, 0)), mode="reflect")
    windows = np.lib.stride_tricks.sliding_window_view(padded, window, axis=0)  # (n, 4, w)
    windows = np.swapaxes(windows, 1, 2)  # (n, w, 4)
    nearness = np.abs(np.einsum("nwk,nvk->nwv", windows, windows)).sum(axis=2)
    medoid = windows[np.arange(len(quats)), np.argmax(nearness, axis=1)]  # (n, 4)
    signs = np.where(np.einsum("nwk,nk->nw", windows, medoid) < 0, -1.0, 1.0)
    median = np.median(windows * signs[..., None], axis=1)
    norms = np.linalg.norm(median, axis=1, keepdims=True)
    # (a window spread over every direction has no median: its medoid stands in)
    return np.where(norms > 1e-6, median / np.maximum(norms, 1e-6), medoid)


@dataclass(frozen=True)
class QuatOutliersConfig(Config):
    window: int = param(9, "odd window length of the local median orientation", ge=3)
    max_deg: float = param(
        30.0, "angle (degrees) from the local median beyond which a sample is an outlier", gt=0
    )

    def check(self) -> None:
        if self.window % 2 == 0:
            self.fail(f"window must be an odd integer >= 3, got {self.window}")


@FILTERS.register("quat_outliers", QuatOutliersConfig)
class QuatOutliersFilter(Filter):
    """Replace orientation outliers by slerp (parameters: :class:`QuatOutliersConfig`)."""

    config: QuatOutliersConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        #: Per training demonstration, which samples' orientations were replaced.
        self.replaced_masks: list[np.ndarray] = []
        self._n_points = 0

    def outliers(self, demo: Demonstration) -> np.ndarray:
        """``(n_points,)`` True where ``demo``'s orientation is an outlier (none without
        orientations)."""
        if demo.orientations is None:
            return np.zeros(demo.n_points, dtype=bool)
        if demo.n_points < self.config.window:
            raise DataError(
                f"filter 'quat_outliers': {demo.source or 'a demonstration'} has {demo.n_points} "
                f"points, fewer than the window of {self.config.window}; lower "
                "preprocess.filters.quat_outliers.window"
            )
        median = local_median(demo.orientations, self.config.window)
        return angle_deg(demo.orientations, median) > self.config.max_deg

    def _clean(self, demo: Demonstration) -> Demonstration:
        outliers = self.outliers(demo)
        kept = ~outliers
        if not outliers.any() or kept.sum() < 2 or demo.orientations is None:
            return demo
        quats = demo.orientations.copy()
        quats[outliers] = slerp(demo.times[kept], quats[kept], demo.times[outliers])
        return demo.replace(orientations=quats)

    def fit(self, demos: DemoSet) -> QuatOutliersFilter:
        """Record which training samples get replaced (for the report)."""
        self.replaced_masks = [self.outliers(demo) for demo in demos]
        self._n_points = sum(d.n_points for d in demos)
        return self

    def transform(self, demos: DemoSet) -> DemoSet:
        return demos.replace([self._clean(d) for d in demos])

    def report(self) -> dict[str, Any]:
        n_replaced = int(sum(int(m.sum()) for m in self.replaced_masks))
        return {
            "n_replaced": n_replaced,
            "fraction_replaced": n_replaced / self._n_points if self._n_points else 0.0,
        }
