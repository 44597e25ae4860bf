"""Resample every demonstration to a fixed number of points, by time or by arc length.

Arc length is that of the positions; the channels (orientations, gripper, joints) are
interpolated at the new samples' times (slerp for orientations, linearly for the others).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from lfdkit.budget import check_memory, trajectory_bytes
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.schema import Config, param
from lfdkit.types import Demonstration, DemoSet


def resample_demo(demo: Demonstration, n_points: int, by: str = "time") -> Demonstration:
    """``demo`` linearly interpolated at ``n_points`` samples uniform in time or arc length
    (its channels at the same samples' times)."""
    if by == "time":
        times = np.linspace(demo.times[0], demo.times[-1], n_points)
        source, target = demo.times, times
    else:
        steps = np.linalg.norm(np.diff(demo.positions, axis=0), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(steps)])
        keep = np.concatenate([[True], steps > 0])  # drop repeated points: arc must increase
        if keep.sum() < 2:
            return resample_demo(demo, n_points, "time")
        source = arc[keep]
        target = np.linspace(0.0, source[-1], n_points)
        times = np.interp(target, source, demo.times[keep])
        demo = demo.take(np.flatnonzero(keep))
    positions = np.stack(
        [np.interp(target, source, demo.positions[:, k]) for k in range(demo.n_dims)], axis=1
    )
    return demo.with_positions(positions, times)


@dataclass(frozen=True)
class ResampleConfig(Config):
    n_points: int = param(200, "samples per demonstration", ge=2)
    by: Literal["time", "arc_length"] = param("time", "evenly spaced in time or in arc length")

    def check(self) -> None:
        check_memory(
            trajectory_bytes(self.n_points),
            "filter 'resample'",
            "lower preprocess.filters.resample.n_points",
        )


@FILTERS.register("resample", ResampleConfig)
class ResampleFilter(Filter):
    """Resample every demonstration (parameters: :class:`ResampleConfig`)."""

    config: ResampleConfig

    def output_points(self, n_points: int) -> int:
        return self.config.n_points

    def transform(self, demos: DemoSet) -> DemoSet:
        return demos.replace(
            [resample_demo(d, self.config.n_points, self.config.by) for d in demos]
        )
