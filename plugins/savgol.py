"""Example user plugin: a Savitzky-Golay smoothing filter.

Enable it from the config with ``preprocess=smooth`` (conf/preprocess/smooth.yaml lists this
file under ``plugins:`` as ``lfdkit:plugins/savgol.py``, a file shipped with lfdkit), or add it
to any chain: ``lfdkit 'plugins=[lfdkit:plugins/savgol.py]' +preprocess.filters.savgol.window=31``.
"""

from __future__ import annotations

from dataclasses import dataclass

from lfdkit.errors import DataError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.schema import Config, param
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class SavgolConfig(Config):
    """The filter's parameters: default, type, range and doc of each, in one place."""

    window: int = param(21, "odd window length, in samples", ge=3)
    order: int = param(3, "polynomial order, smaller than window", ge=0)

    def check(self) -> None:  # what involves several fields, or more than a range
        if self.window % 2 == 0:
            self.fail(f"window must be odd and >= 3, got {self.window}")
        if self.order >= self.window:
            self.fail(f"order must be in [0, window), got {self.order}")


@FILTERS.register("savgol", SavgolConfig)
class SavgolFilter(Filter):
    """Smooth each coordinate with a Savitzky-Golay filter."""

    config: SavgolConfig

    def transform(self, demos: DemoSet) -> DemoSet:
        from scipy.signal import savgol_filter  # 1 s to import: not when plugins are listed

        window, order = self.config.window, self.config.order
        out = []
        for demo in demos:
            if demo.n_points < window:
                raise DataError(
                    f"filter 'savgol': {demo.source or 'a demonstration'} has {demo.n_points} "
                    f"points, fewer than window={window}; lower the window"
                )
            smooth = savgol_filter(demo.positions, window, order, axis=0)
            out.append(demo.with_positions(smooth))
        return demos.replace(out)
