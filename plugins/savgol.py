"""Example user plugin: a Savitzky-Golay smoothing filter.

Enable it from the config with ``preprocess=smooth`` (conf/preprocess/smooth.yaml lists this
file under ``plugins:`` as ``lfdkit:plugins/savgol.py``, a file shipped with lfdkit), or add it
to any chain: ``lfdkit 'plugins=[lfdkit:plugins/savgol.py]' +preprocess.filters.savgol.window=31``.
"""

from __future__ import annotations

from lfdkit.errors import ConfigError, DataError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.types import DemoSet


@FILTERS.register("savgol")
class SavgolFilter(Filter):
    """Smooth each coordinate with a Savitzky-Golay filter.

    Args:
        window: odd window length in samples.
        order: polynomial order, smaller than ``window``.
    """

    def __init__(self, window: int = 21, order: int = 3) -> None:
        if window < 3 or window % 2 == 0:
            raise ConfigError(f"filter 'savgol': window must be odd and >= 3, got {window}")
        if not 0 <= order < window:
            raise ConfigError(f"filter 'savgol': order must be in [0, window), got {order}")
        self.window, self.order = window, order

    def transform(self, demos: DemoSet) -> DemoSet:
        from scipy.signal import savgol_filter  # 1 s to import: not when plugins are listed

        out = []
        for demo in demos:
            if demo.n_points < self.window:
                raise DataError(
                    f"filter 'savgol': {demo.source or 'a demonstration'} has {demo.n_points} "
                    f"points, fewer than window={self.window}; lower the window"
                )
            smooth = savgol_filter(demo.positions, self.window, self.order, axis=0)
            out.append(demo.with_positions(smooth))
        return demos.replace(out)
