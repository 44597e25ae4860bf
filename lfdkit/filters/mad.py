"""MAD outlier clipping (paper eq. 4-6).

Per demonstration and per axis: ``median``, ``MAD = median(|P - median|)``, bounds
``median +- a * b * MAD``, and every coordinate outside the bounds is clipped to the bound.
With ``window`` set, median and MAD are taken over a sliding window of that many samples (a
Hampel-style local version), which also catches spikes that stay inside the global range of a
coordinate; ``window: null`` is the paper's global form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.errors import DataError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.schema import Config, param
from lfdkit.types import DemoSet


def mad_bounds(
    positions: np.ndarray, a: float, b: float, window: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (eq. 5), shaped like ``positions`` ``(n_points, n_dims)``."""
    if window is None:
        median = np.median(positions, axis=0, keepdims=True)
        mad = np.median(np.abs(positions - median), axis=0, keepdims=True)
        median = np.broadcast_to(median, positions.shape)
        mad = np.broadcast_to(mad, positions.shape)
    else:
        half = window // 2
        padded = np.pad(positions, ((half, half), (0, 0)), mode="reflect")
        windows = np.lib.stride_tricks.sliding_window_view(padded, window, axis=0)
        median = np.median(windows, axis=-1)  # (n_points, n_dims, window) -> (n_points, n_dims)
        mad = np.median(np.abs(windows - median[..., None]), axis=-1)
    half_width = a * b * mad
    return median - half_width, median + half_width


@dataclass(frozen=True)
class MadConfig(Config):
    a: float = param(1.4826, "consistency constant: a * MAD estimates a Gaussian's sigma", gt=0)
    b: float = param(3.0, "tolerance, in those sigmas", gt=0)
    window: int | None = param(None, "odd sliding-window length (local bounds); null: global", ge=3)

    def check(self) -> None:
        if self.window is not None and self.window % 2 == 0:
            self.fail(f"window must be an odd integer >= 3, got {self.window}")


@FILTERS.register("mad", MadConfig)
class MadFilter(Filter):
    """Clip outliers to the MAD bounds (parameters: :class:`MadConfig`)."""

    config: MadConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self.clipped_masks: list[np.ndarray] = []
        #: Per training demonstration, how far each point was moved (0: kept).
        self.clip_distances: list[np.ndarray] = []
        self._n_points = 0

    def _clip(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        window = self.config.window
        if window is not None and len(positions) < window:
            raise DataError(
                f"filter 'mad': a demonstration has {len(positions)} points, fewer than the "
                f"window of {window}; lower preprocess.filters.mad.window"
            )
        low, high = mad_bounds(positions, self.config.a, self.config.b, window)
        clipped = np.clip(positions, low, high)
        return clipped, np.any(clipped != positions, axis=1)

    def fit(self, demos: DemoSet) -> MadFilter:
        """Record which training points get clipped (for the report); bounds are per demo."""
        clipped = [self._clip(demo.positions)[0] for demo in demos]
        self.clip_distances = [
            np.linalg.norm(c - demo.positions, axis=1)
            for c, demo in zip(clipped, demos, strict=True)
        ]
        self.clipped_masks = [moved > 0 for moved in self.clip_distances]
        self._n_points = sum(d.n_points for d in demos)
        return self

    def transform(self, demos: DemoSet) -> DemoSet:
        return demos.replace([d.with_positions(self._clip(d.positions)[0]) for d in demos])

    def forward(self, positions: np.ndarray) -> np.ndarray:
        return self._clip(positions)[0]

    def figure_data(self) -> dict[str, Any]:
        return {"clipped": list(self.clip_distances)}

    def report(self) -> dict[str, Any]:
        n_clipped = int(sum(int(m.sum()) for m in self.clipped_masks))
        return {
            "n_clipped": n_clipped,
            "fraction_clipped": n_clipped / self._n_points if self._n_points else 0.0,
        }
