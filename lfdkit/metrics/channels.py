"""Metrics of a trajectory's channels, beside the position metrics.

Each metric names the :class:`~lfdkit.types.Demonstration` channel it scores (``channel``) and
takes the arrays :meth:`ChannelMetric.of` draws from a demonstration. The pipeline scores them
whenever the generated trajectory and the references both carry the channel (listing them in
``metrics:`` is not needed, and harmless on data without it):

* ``orientation_error``: mean angle in degrees between time-aligned orientations (the
  candidate slerped to the reference's samples, uniformly in normalised time);
* ``gripper_timing``: mean error in seconds (from each trajectory's start) of the first close
  (the gripper rising through 0.5) and the first open after it (falling through 0.5); a switch
  only one side makes counts as the reference's duration, none on either side as 0.
"""

from __future__ import annotations

import numpy as np

from lfdkit.channels import angle_deg, slerp
from lfdkit.errors import DataError
from lfdkit.metrics.base import Metric
from lfdkit.registry import METRICS
from lfdkit.types import Demonstration

#: The gripper value a close or open switch crosses.
GRIPPER_THRESHOLD = 0.5


class ChannelMetric(Metric):
    """A metric of one channel: ``__call__`` takes what :meth:`of` returns for each side."""

    channel: str = ""

    def of(self, demo: Demonstration) -> np.ndarray:
        """The array of ``demo`` this metric compares."""
        raise NotImplementedError


def _checked(name: str, role: str, values: np.ndarray, width: int) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim != 2 or array.shape[1] != width or len(array) < 1:
        raise DataError(f"metric '{name}': {role} has shape {array.shape}; expected (n, {width})")
    if not np.all(np.isfinite(array)):
        raise DataError(f"metric '{name}': {role} contains NaN or inf")
    return array


@METRICS.register("orientation_error")
class OrientationError(ChannelMetric):
    """Mean angle (degrees) between ``(n, 4)`` xyzw orientations, time-aligned."""

    channel = "orientations"
    unit = "deg"

    def of(self, demo: Demonstration) -> np.ndarray:
        assert demo.orientations is not None
        return demo.orientations

    def __call__(self, candidate: np.ndarray, reference: np.ndarray) -> float:
        candidate = _checked("orientation_error", "candidate", candidate, 4)
        reference = _checked("orientation_error", "reference", reference, 4)
        if len(candidate) != len(reference):
            if len(candidate) == 1:
                candidate = np.repeat(candidate, len(reference), axis=0)
            else:
                phase = np.linspace(0.0, 1.0, len(candidate))
                candidate = slerp(phase, candidate, np.linspace(0.0, 1.0, len(reference)))
        return float(np.mean(angle_deg(candidate, reference)))


def switch_times(times: np.ndarray, gripper: np.ndarray) -> list[float | None]:
    """``[first close, first open after it]`` in seconds from ``times[0]`` (``None``: no such
    switch), the crossing of 0.5 interpolated between the samples either side of it."""
    closed = gripper >= GRIPPER_THRESHOLD
    changes = np.flatnonzero(closed[1:] != closed[:-1]) + 1
    closes = changes[closed[changes]]
    found: list[float | None] = [None, None]
    if len(closes):
        opens = changes[(changes > closes[0]) & ~closed[changes]]
        for slot, index in enumerate([closes[0], *opens[:1]]):
            before, after = gripper[index - 1], gripper[index]
            weight = (GRIPPER_THRESHOLD - before) / (after - before)
            crossing = times[index - 1] + weight * (times[index] - times[index - 1])
            found[slot] = float(crossing - times[0])
    return found


@METRICS.register("gripper_timing")
class GripperTiming(ChannelMetric):
    """Error (s) of the first close and open switch times; arrays ``(n, 2)`` of
    ``[time s, gripper]``."""

    channel = "gripper"
    unit = "s"

    def of(self, demo: Demonstration) -> np.ndarray:
        assert demo.gripper is not None
        return np.c_[demo.times, demo.gripper]

    def __call__(self, candidate: np.ndarray, reference: np.ndarray) -> float:
        candidate = _checked("gripper_timing", "candidate", candidate, 2)
        reference = _checked("gripper_timing", "reference", reference, 2)
        duration = float(reference[-1, 0] - reference[0, 0])
        errors = []
        for made, shown in zip(
            switch_times(candidate[:, 0], candidate[:, 1]),
            switch_times(reference[:, 0], reference[:, 1]),
            strict=True,
        ):
            if made is None and shown is None:
                continue
            errors.append(duration if made is None or shown is None else abs(made - shown))
        return float(np.mean(errors)) if errors else 0.0
