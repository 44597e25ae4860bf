"""The generalisation task: a new start, goal and via-points (the config's top-level ``task:``).

``task.start`` / ``task.goal`` are points in the dataset's own units (``[x, y]`` or ``[x, y, z]``).
When both are null, the task is derived from the demonstrations so that any dataset gets a
task that differs from what was shown (:func:`derive_task`): the demonstrations' mean
start-goal chord is turned by ``turn_deg`` about its midpoint (in the demonstrations' plane for
3D data), stretched by ``stretch`` and moved by ``shift`` chord lengths along and across
itself. Via-points (``task.via_points``) are always given explicitly.

A task may also give the orientation at the start and at the goal, ``task.start_orientation``
and ``task.goal_orientation``: unit quaternions ``[x, y, z, w]`` (both or neither), for
demonstrations that carry orientations. The generaliser then turns the trajectory's
orientations so that they begin and end there (:meth:`lfdkit.generalisers.base.Generaliser.
generalise`); positions are generalised as without them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfdkit.errors import ConfigError, DataError
from lfdkit.types import MAX_MAGNITUDE, DemoSet

#: Start and goal closer than this fraction of their magnitude cannot be told apart in float64
#: (after the affine map's arithmetic): a derived task moved that far is refused.
MIN_RELATIVE_CHORD = 1e-9

#: The keys of the ``task:`` node and their defaults (``conf/config.yaml`` sets the same).
DEFAULTS: dict[str, Any] = {
    "start": None,
    "goal": None,
    "via_points": [],
    "turn_deg": 30.0,
    "stretch": 1.5,
    "shift": [0.3, -0.3],
    "start_orientation": None,
    "goal_orientation": None,
}


@dataclass(frozen=True)
class Task:
    """Where the generalised trajectory must go, in dataset units.

    Attributes:
        start, goal: ``(n_dims,)`` points.
        via_points: ``(n_dims,)`` points visited in order.
        derived: True when start and goal were derived from the demonstrations.
        start_orientation, goal_orientation: ``(4,)`` unit quaternions xyzw at the start and
            the goal, or ``None`` (both or neither).
    """

    start: np.ndarray
    goal: np.ndarray
    via_points: list[np.ndarray] = field(default_factory=list)
    derived: bool = False
    start_orientation: np.ndarray | None = None
    goal_orientation: np.ndarray | None = None

    def report(self) -> dict[str, Any]:
        """The task as plain lists, for ``metrics.json``."""
        report: dict[str, Any] = {
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "via_points": [v.tolist() for v in self.via_points],
            "derived": self.derived,
        }
        if self.start_orientation is not None and self.goal_orientation is not None:
            report["start_orientation"] = self.start_orientation.tolist()
            report["goal_orientation"] = self.goal_orientation.tolist()
        return report


def quaternion(value: Any, key: str) -> np.ndarray:
    """``value`` as a ``(4,)`` unit quaternion xyzw; ConfigError naming ``key`` otherwise."""
    try:
        quat = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{key} = {value!r} is not a list of numbers") from err
    norm = float(np.linalg.norm(quat)) if quat.shape == (4,) else 0.0
    if quat.shape != (4,) or not np.isfinite(norm) or norm < 1e-6:
        raise ConfigError(
            f"{key} = {value!r} should be a unit quaternion [x, y, z, w] (scipy's order)"
        )
    return quat / norm


def _point(value: Any, key: str, n_dims: int) -> np.ndarray:
    try:
        point = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{key} = {value!r} is not a list of numbers") from err
    if point.shape != (n_dims,):
        raise ConfigError(
            f"{key} = {value!r} needs {n_dims} coordinates (the dataset's dims): "
            f"[{', '.join(['x', 'y', 'z', 'w'][: min(n_dims, 4)])}] in dataset units"
        )
    if not np.all(np.isfinite(point)):
        raise ConfigError(f"{key} = {value!r} contains NaN or inf")
    largest = float(np.max(np.abs(point)))
    if largest > MAX_MAGNITUDE:
        raise ConfigError(
            f"{key} = {value!r} has a coordinate of magnitude {largest:.3g}, beyond the "
            f"{MAX_MAGNITUDE:g} lfdkit computes with; give it in the dataset's units"
        )
    return point


def task_settings(node: Any) -> dict[str, Any]:
    """The ``task:`` node checked for unknown keys and filled with :data:`DEFAULTS`."""
    if node is None:
        node = {}
    if not isinstance(node, Mapping):
        raise ConfigError(
            f"task = {node!r} should be a mapping such as {{start: [..], goal: [..]}}"
        )
    unknown = sorted(set(node) - set(DEFAULTS))
    if unknown:
        from lfdkit.names import did_you_mean

        hint = did_you_mean(unknown[0], DEFAULTS, "task.")
        raise ConfigError(f"task has no key '{unknown[0]}'.{hint} Its keys: {sorted(DEFAULTS)}")
    settings = {**DEFAULTS, **{k: v for k, v in node.items()}}
    if (settings["start"] is None) != (settings["goal"] is None):
        raise ConfigError(
            "give both task.start and task.goal, or neither (then both are derived from the "
            "demonstrations by task.turn_deg, task.stretch and task.shift)"
        )
    if (settings["start_orientation"] is None) != (settings["goal_orientation"] is None):
        raise ConfigError(
            "give both task.start_orientation and task.goal_orientation ([x, y, z, w]), or "
            "neither (then orientations turn with the positions' map)"
        )
    for key in ("turn_deg", "stretch"):
        value = settings[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise ConfigError(f"task.{key} = {value!r} should be a finite number")
    if not settings["stretch"] > 0:
        raise ConfigError(f"task.stretch = {settings['stretch']!r} should be > 0")
    shift = settings["shift"]
    if (
        not isinstance(shift, Sequence)
        or len(shift) != 2
        or not all(
            isinstance(s, (int, float)) and not isinstance(s, bool) and np.isfinite(s)
            for s in shift
        )
    ):
        raise ConfigError(
            f"task.shift = {shift!r} should be [along, across]: two finite numbers (chord lengths)"
        )
    if not isinstance(settings["via_points"], Sequence) or isinstance(settings["via_points"], str):
        raise ConfigError(
            f"task.via_points = {settings['via_points']!r} should be a list of points [[x, y], ...]"
        )
    return settings


def is_set(node: Any) -> bool:
    """Whether the ``task:`` node names any point (start, goal or via-points)."""
    settings = task_settings(node)
    return settings["start"] is not None or bool(settings["via_points"])


def plane_basis(points: np.ndarray) -> np.ndarray:
    """``(2, n_dims)`` orthonormal rows spanning the best-fitting plane of ``points``.

    For 3D points the rows are oriented to read as the data does from above: the first is the
    world x axis projected onto the plane (else y), the second the plane's direction closest
    to the world y axis, perpendicular to the first. A board tilted by less than 90 degrees so
    shows its writing upright and unmirrored.
    """
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    if points.shape[1] != 3 or len(vt) < 3:
        return vt[:2]
    normal = vt[2] if vt[2][2] >= 0 else -vt[2]
    first = np.eye(3)[0] - normal[0] * normal
    if np.linalg.norm(first) < 1e-6:  # the plane is perpendicular to x
        first = np.eye(3)[1] - normal[1] * normal
    first /= np.linalg.norm(first)
    second = np.cross(normal, first)
    return np.stack([first, second])


def derive_task(
    demos: DemoSet, turn_deg: float, stretch: float, shift: Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    """A new ``(start, goal)`` that differs from the demonstrations'.

    The mean start ``a`` and goal ``b`` of ``demos`` (dataset units) define the chord. It is
    turned by ``turn_deg`` about its midpoint within the demonstrations' plane (the plane of
    all their points for 3D data), scaled by ``stretch`` about the midpoint, and the midpoint
    moves by ``shift[0]`` chord lengths along the old chord and ``shift[1]`` across it.
    """
    starts = np.stack([d.positions[0] for d in demos])
    goals = np.stack([d.positions[-1] for d in demos])
    start, goal = starts.mean(axis=0), goals.mean(axis=0)
    chord = goal - start
    length = float(np.linalg.norm(chord))
    points = np.concatenate([d.positions for d in demos])
    extent = float(np.max(np.ptp(points, axis=0)))
    if length <= 1e-9 * max(extent, 1e-300):
        raise DataError(
            "the demonstrations start and end at the same point (a closed curve), so no task "
            "can be derived from their chord; give task.start, task.goal and a via-point"
        )
    if points.shape[1] == 1:
        raise DataError("a task cannot be derived for 1D demonstrations; give task.start/goal")
    basis = plane_basis(points)
    along = chord / length
    # The in-plane direction across the chord (its left normal within the plane).
    across = basis[1] * (basis[0] @ along) - basis[0] * (basis[1] @ along)
    if points.shape[1] == 2:
        across = np.array([-along[1], along[0]])
    across /= max(float(np.linalg.norm(across)), 1e-300)
    angle = np.deg2rad(turn_deg)
    half = 0.5 * stretch * length * (np.cos(angle) * along + np.sin(angle) * across)
    offset = length * (shift[0] * along + shift[1] * across)
    middle = 0.5 * (start + goal) + offset
    _check_derived(middle - half, middle + half, half, 0.5 * (start + goal), stretch, shift)
    return middle - half, middle + half


def _check_derived(
    start: np.ndarray,
    goal: np.ndarray,
    half: np.ndarray,
    centre: np.ndarray,
    stretch: float,
    shift: Sequence[float],
) -> None:
    """Raise :class:`ConfigError` naming ``task.stretch`` or ``task.shift`` when the derived
    ``start`` and ``goal`` (``half`` the chord apart; the demonstrations' chord has its middle
    at ``centre``) lie beyond the range lfdkit computes with, or are so close compared with
    their distance from the origin that float64 cannot tell them apart."""
    stretched, shifted = f"task.stretch = {stretch!r}", f"task.shift = {list(shift)!r}"
    with np.errstate(over="ignore", invalid="ignore"):
        largest = float(np.max(np.abs(np.concatenate([start, goal]))))
        chord = float(np.linalg.norm(goal - start))
        half_length = float(np.linalg.norm(half))
    if not np.isfinite(largest) or largest > MAX_MAGNITUDE:
        cause = stretched if half_length >= 0.5 * largest else shifted
        raise ConfigError(
            f"{cause} puts the derived task's start and goal at magnitude {largest:.3g}, beyond "
            f"the {MAX_MAGNITUDE:g} lfdkit computes with; lower it (or give task.start and "
            "task.goal)"
        )
    if not chord > MIN_RELATIVE_CHORD * largest:
        small = half_length <= MIN_RELATIVE_CHORD * float(np.max(np.abs(centre)))
        cause = f"{stretched} shrinks" if small else f"{shifted} moves"
        raise ConfigError(
            f"{cause} the derived task so that its start and goal, {chord:.3g} apart at "
            f"{largest:.3g} from the origin, cannot be told apart in float64; change it (or "
            "give task.start and task.goal)"
        )


def resolve_task(node: Any, n_dims: int, demos: DemoSet | None) -> Task:
    """The :class:`Task` of a ``task:`` node for ``n_dims``-D trajectories.

    ``demos`` (dataset units) are needed only when start and goal are derived.
    """
    settings = task_settings(node)
    if settings["start"] is None:
        if demos is None:
            raise ConfigError(
                "task.start and task.goal are null and there are no demonstrations to derive "
                "them from; give both"
            )
        start, goal = derive_task(
            demos, settings["turn_deg"], settings["stretch"], settings["shift"]
        )
        derived = True
    else:
        start = _point(settings["start"], "task.start", n_dims)
        goal = _point(settings["goal"], "task.goal", n_dims)
        derived = False
    vias = [
        _point(v, f"task.via_points[{i}]", n_dims) for i, v in enumerate(settings["via_points"])
    ]
    turns = [
        None if settings[key] is None else quaternion(settings[key], f"task.{key}")
        for key in ("start_orientation", "goal_orientation")
    ]
    return Task(start, goal, vias, derived, *turns)
