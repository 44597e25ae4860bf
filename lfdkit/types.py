"""Data passed between pipeline stages.

A :class:`Demonstration` is one recorded motion: positions ``(n_points, n_dims)`` in the
dataset's units (``units``), time stamps ``(n_points,)`` in seconds, and an optional label (the
class of the motion: a digit, a letter, a LASA shape name). A :class:`DemoSet` is the collection a
stage consumes and produces, with free-form metadata (dataset name, units, provenance).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfdkit.errors import DataError

#: Bounds of the magnitude of positions: their squared distances must stay normal float64s,
#: else every metric would overflow to inf or underflow to a perfect-looking 0.
MIN_MAGNITUDE, MAX_MAGNITUDE = 1e-100, 1e100


def magnitude_problem(values: np.ndarray, name: str = "positions") -> str | None:
    """Why the finite ``values`` cannot be computed with (``None``: they can): a magnitude
    above 1e100, or a non-zero magnitude or spread below 1e-100."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return None
    return _range_problem(float(np.max(finite)), float(np.min(finite)), name)


def _range_problem(highest: float, lowest: float, name: str) -> str | None:
    """:func:`magnitude_problem` of finite values whose largest is ``highest`` and smallest
    ``lowest``."""
    largest = max(abs(highest), abs(lowest))
    spread = highest - lowest
    if largest > MAX_MAGNITUDE or 0 < largest < MIN_MAGNITUDE or 0 < spread < MIN_MAGNITUDE:
        return (
            f"has {name} of magnitude {largest:.3g} spread over {spread:.3g}; lfdkit computes "
            f"with values between {MIN_MAGNITUDE:g} and {MAX_MAGNITUDE:g}: convert them to "
            "another unit (and set dataset.units)"
        )
    return None


def positions_usable(positions: np.ndarray) -> bool:
    """Whether a float64 ``(n_points, n_dims)`` array passes :class:`Demonstration`'s position
    checks (finite, magnitudes in range): two passes, for code that then builds the
    demonstration with :meth:`Demonstration.trusted`."""
    highest, lowest = float(positions.max()), float(positions.min())
    finite = math.isfinite(highest) and math.isfinite(lowest)
    return finite and _range_problem(highest, lowest, "positions") is None


@dataclass(frozen=True)
class Demonstration:
    """One motion.

    Attributes:
        positions: ``(n_points, n_dims)`` float array in ``units``.
        times: ``(n_points,)`` strictly increasing time stamps in seconds.
        label: class of the motion (``"7"``, ``"A"``, ``"Sshape"``) or ``None``.
        units: unit of ``positions`` (``"mm"``, ``"m"``, ``"lasa"``).
        source: where it came from (a file path, ``"handwriting:7#3"``), for error messages.
    """

    positions: np.ndarray
    times: np.ndarray
    label: str | None = None
    units: str = "unit"
    source: str = ""

    def __post_init__(self) -> None:
        # Each check is one pass over the array (a generated trajectory is built on a robot's
        # control path): NaN turns the maximum into NaN, and strictly increasing time stamps
        # with finite ends are all finite.
        positions = np.asarray(self.positions, dtype=float)
        if positions.ndim != 2 or positions.shape[0] < 2 or positions.shape[1] < 1:
            raise DataError(
                f"demonstration{self._where} has positions of shape {positions.shape}; "
                "expected (n_points, n_dims) with at least 2 points"
            )
        highest, lowest = float(positions.max()), float(positions.min())
        if not (math.isfinite(highest) and math.isfinite(lowest)):
            bad = int(np.argmax(~np.isfinite(positions).all(axis=1)))
            raise DataError(
                f"demonstration{self._where} has NaN or inf at point {bad}; "
                "remove or interpolate missing samples before loading"
            )
        problem = _range_problem(highest, lowest, "positions")
        if problem:
            raise DataError(f"demonstration{self._where} {problem}")
        times = np.asarray(self.times, dtype=float).reshape(-1)
        if times.shape[0] != positions.shape[0]:
            raise DataError(
                f"demonstration{self._where} has {times.shape[0]} time stamps for "
                f"{positions.shape[0]} points; give one time stamp per point"
            )
        increasing = bool((times[1:] > times[:-1]).all())
        if not (increasing and math.isfinite(times[0]) and math.isfinite(times[-1])):
            raise DataError(
                f"demonstration{self._where} has time stamps that are not finite and strictly "
                "increasing; sort the samples or drop duplicated time stamps"
            )
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "times", times)
        if self.label is not None:
            object.__setattr__(self, "label", str(self.label))

    @property
    def _where(self) -> str:
        return f" in {self.source}" if self.source else ""

    @classmethod
    def trusted(
        cls,
        positions: np.ndarray,
        times: np.ndarray,
        label: str | None = None,
        units: str = "unit",
        source: str = "",
    ) -> Demonstration:
        """A demonstration of arrays that lfdkit's own code computed from checked ones, not
        checked again: ``positions`` a float64 ``(n_points, n_dims)`` array within the bounds
        above, ``times`` a float64 ``(n_points,)`` strictly increasing one. The checks cost a
        1000-point trajectory as much as the mean learner's generation itself; never use this
        for data from outside lfdkit (files, user code, another library's output)."""
        demonstration = object.__new__(cls)
        for name, value in (
            ("positions", positions),
            ("times", times),
            ("label", None if label is None else str(label)),
            ("units", units),
            ("source", source),
        ):
            object.__setattr__(demonstration, name, value)
        return demonstration

    @classmethod
    def from_positions(
        cls, positions: np.ndarray, duration: float = 1.0, **kwargs: Any
    ) -> Demonstration:
        """A demonstration sampled uniformly over ``duration`` seconds."""
        positions = np.asarray(positions, dtype=float)
        n_points = positions.shape[0] if positions.ndim else 0
        return cls(positions, np.linspace(0.0, duration, max(n_points, 1)), **kwargs)

    @property
    def n_points(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_dims(self) -> int:
        return int(self.positions.shape[1])

    @property
    def start(self) -> np.ndarray:
        return self.positions[0]

    @property
    def goal(self) -> np.ndarray:
        return self.positions[-1]

    def with_positions(
        self, positions: np.ndarray, times: np.ndarray | None = None
    ) -> Demonstration:
        """A copy with new positions (and, if given, new time stamps), checked like any."""
        times = self.times if times is None else times
        return type(self)(positions, times, self.label, self.units, self.source)


@dataclass(frozen=True)
class DemoSet:
    """A non-empty set of demonstrations sharing one dimensionality and unit."""

    demos: tuple[Demonstration, ...]
    name: str = "demos"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        demos = tuple(self.demos)
        if not demos:
            raise DataError(f"dataset '{self.name}' holds no demonstrations")
        dims = {d.n_dims for d in demos}
        if len(dims) > 1:
            detail = ", ".join(f"{d.source or i}: {d.n_dims}D" for i, d in enumerate(demos))
            raise DataError(
                f"dataset '{self.name}' mixes dimensions ({detail}); "
                "every demonstration must have the same number of coordinates"
            )
        object.__setattr__(self, "demos", demos)

    def __len__(self) -> int:
        return len(self.demos)

    def __iter__(self) -> Iterator[Demonstration]:
        return iter(self.demos)

    def __getitem__(self, index: int) -> Demonstration:
        return self.demos[index]

    @property
    def n_dims(self) -> int:
        return self.demos[0].n_dims

    @property
    def units(self) -> str:
        return self.demos[0].units

    @property
    def labels(self) -> list[str | None]:
        """Distinct labels in order of first appearance."""
        return list(dict.fromkeys(d.label for d in self.demos))

    def with_label(self, label: str | None) -> DemoSet:
        """The demonstrations of one class."""
        chosen = tuple(d for d in self.demos if d.label == label)
        if not chosen:
            raise DataError(
                f"dataset '{self.name}' has no demonstration labelled {label!r}; "
                f"labels present: {self.labels}"
            )
        return self.replace(chosen)

    def replace(self, demos: Sequence[Demonstration], **metadata: Any) -> DemoSet:
        """A set with other demonstrations and the same name and (updated) metadata."""
        return DemoSet(tuple(demos), self.name, {**self.metadata, **metadata})

    def stack(self) -> np.ndarray:
        """Positions as one ``(n_demos, n_points, n_dims)`` array (equal lengths required)."""
        lengths = {d.n_points for d in self.demos}
        if len(lengths) > 1:
            raise DataError(
                f"dataset '{self.name}' has demonstrations of different lengths {sorted(lengths)}; "
                "add a 'resample' filter to the preprocessing chain"
            )
        return np.stack([d.positions for d in self.demos])
