"""Data passed between pipeline stages.

A :class:`Demonstration` is one recorded motion: positions ``(n_points, n_dims)`` in the
dataset's units (``units``), time stamps ``(n_points,)`` in seconds, and an optional label (the
class of the motion: a digit, a letter, a LASA shape name). Beside the positions it may carry
three optional channels, one row per sample: ``orientations`` (unit quaternions, **xyzw**: scipy's,
ROS's and robosuite's order), ``gripper`` (0 open .. 1 closed) and ``joints`` (the arm's joint
angles). A :class:`DemoSet` is the collection a stage consumes and produces, with free-form
metadata (dataset name, units, provenance).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfdkit.errors import DataError

#: The optional per-sample channels of a :class:`Demonstration`, beside its positions.
CHANNELS = ("orientations", "gripper", "joints")
#: A quaternion shorter than this cannot be normalised into a rotation.
MIN_QUATERNION_NORM = 1e-6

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


def continuous_quaternions(quats: np.ndarray) -> np.ndarray:
    """``(n, 4)`` quaternions with each one's sign chosen nearer the one before (``q`` and
    ``-q`` are the same rotation): the same rotations without sign flips along the sequence."""
    quats = np.array(quats, dtype=float)
    if len(quats) > 1:
        flips = np.einsum("ij,ij->i", quats[1:], quats[:-1]) < 0
        signs = np.cumprod(np.where(flips, -1.0, 1.0))
        quats[1:] *= signs[:, None]
    return quats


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
        orientations: ``(n_points, 4)`` unit quaternions **xyzw** (scipy's ``Rotation.as_quat``
            order), or ``None``. Normalised on load, and made sign-continuous (``q`` and ``-q``
            are one rotation: each sample takes the sign nearer the one before).
        gripper: ``(n_points,)`` in ``[0, 1]``, 0 open .. 1 closed, or ``None``.
        joints: ``(n_points, n_joints)`` joint angles (rad), or ``None``.
        joint_names: the ``n_joints`` names of ``joints``' columns, or ``None``.

    The channels are optional and independent; :mod:`lfdkit.channels` turns them into feature
    columns for the learners and back.
    """

    positions: np.ndarray
    times: np.ndarray
    label: str | None = None
    units: str = "unit"
    source: str = ""
    orientations: np.ndarray | None = None
    gripper: np.ndarray | None = None
    joints: np.ndarray | None = None
    joint_names: tuple[str, ...] | None = None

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
        extras = (self.orientations, self.gripper, self.joints, self.joint_names)
        if any(extra is not None for extra in extras):
            self._check_channels()

    def _check_channels(self) -> None:
        """Shapes, finiteness and ranges of the optional channels; quaternions normalised and
        made sign-continuous."""
        n_points = self.n_points
        if self.orientations is not None:
            quats = self._channel("orientations", self.orientations, (n_points, 4))
            norms = np.linalg.norm(quats, axis=1)
            if norms.min() < MIN_QUATERNION_NORM:
                bad = int(np.argmin(norms))
                raise DataError(
                    f"demonstration{self._where} has an orientation of norm {norms[bad]:.3g} at "
                    f"sample {bad}, not a rotation; give unit quaternions (x, y, z, w)"
                )
            object.__setattr__(self, "orientations", continuous_quaternions(quats / norms[:, None]))
        if self.gripper is not None:
            gripper = self._channel("gripper", self.gripper, (n_points,))
            if gripper.min() < 0.0 or gripper.max() > 1.0:
                bad = int(np.argmax((gripper < 0.0) | (gripper > 1.0)))
                raise DataError(
                    f"demonstration{self._where} has gripper {gripper[bad]:.3g} at sample {bad}; "
                    "the gripper channel runs from 0 (open) to 1 (closed): rescale it"
                )
            object.__setattr__(self, "gripper", gripper)
        if self.joints is not None:
            joints = np.asarray(self.joints, dtype=float)
            if joints.ndim == 1:
                joints = joints[:, None]
            width = joints.shape[1] if joints.ndim == 2 and joints.shape[1] else 1
            joints = self._channel("joints", joints, (n_points, width))
            object.__setattr__(self, "joints", joints)
            if self.joint_names is not None:
                names = tuple(str(name) for name in self.joint_names)
                if len(names) != joints.shape[1]:
                    raise DataError(
                        f"demonstration{self._where} names {len(names)} joints for "
                        f"{joints.shape[1]} joint columns; give one name per column"
                    )
                object.__setattr__(self, "joint_names", names)
        elif self.joint_names is not None:
            raise DataError(f"demonstration{self._where} names joints but has no joint angles")

    def _channel(self, name: str, values: Any, shape: tuple[int, ...]) -> np.ndarray:
        """``values`` as a finite float array of ``shape``, else one DataError line."""
        try:
            array = np.asarray(values, dtype=float)
        except (TypeError, ValueError) as err:
            raise DataError(f"demonstration{self._where} has {name} that are not numbers") from err
        if array.shape != shape:
            raise DataError(
                f"demonstration{self._where} has {name} of shape {array.shape}; expected "
                f"{shape}: one row per point"
            )
        finite = np.isfinite(array.reshape(len(array), -1)).all(axis=1)
        if not finite.all():
            raise DataError(
                f"demonstration{self._where} has NaN or inf in {name} at sample "
                f"{int(np.argmin(finite))}; remove or interpolate missing samples before loading"
            )
        return array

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
            ("orientations", None),
            ("gripper", None),
            ("joints", None),
            ("joint_names", None),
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

    @property
    def channels(self) -> dict[str, np.ndarray]:
        """The optional channels this demonstration carries, by name (:data:`CHANNELS`)."""
        present = {name: getattr(self, name) for name in CHANNELS}
        return {name: value for name, value in present.items() if value is not None}

    def with_positions(
        self, positions: np.ndarray, times: np.ndarray | None = None
    ) -> Demonstration:
        """A copy with new positions (and, if given, new time stamps), checked like any.

        The channels are carried through: index-aligned without new ``times``, else
        interpolated at them (:func:`lfdkit.channels.at_times`: slerp for orientations, linear
        for the gripper and joints)."""
        if not self.channels:
            times = self.times if times is None else times
            return type(self)(positions, times, self.label, self.units, self.source)
        if times is None:
            return self.replace(positions=positions)
        from lfdkit.channels import at_times

        return self.replace(positions=positions, times=times, **at_times(self, times))

    def replace(self, **changes: Any) -> Demonstration:
        """A copy with some fields changed (``positions=...``, ``orientations=None``), checked
        like any."""
        return dataclasses.replace(self, **changes)

    def take(self, indices: np.ndarray) -> Demonstration:
        """The samples at ``indices`` (increasing), with their channels."""
        channels = {name: value[indices] for name, value in self.channels.items()}
        return self.replace(
            positions=self.positions[indices], times=self.times[indices], **channels
        )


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
        for name in CHANNELS:
            carrying = [getattr(d, name) is not None for d in demos]
            if any(carrying) and not all(carrying):
                with_it, without = carrying.index(True), carrying.index(False)
                raise DataError(
                    f"dataset '{self.name}' mixes demonstrations with and without {name} "
                    f"({demos[with_it].source or with_it} has them, "
                    f"{demos[without].source or without} not); every demonstration must carry "
                    "the same channels"
                )
        widths = {d.joints.shape[1] for d in demos if d.joints is not None}
        if len(widths) > 1:
            raise DataError(
                f"dataset '{self.name}' mixes demonstrations of {sorted(widths)} joints; every "
                "demonstration must have the same joints"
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
    def channels(self) -> list[str]:
        """The optional channels every demonstration carries (:data:`CHANNELS` order)."""
        return list(self.demos[0].channels)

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
