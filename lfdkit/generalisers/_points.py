"""Checks and helpers shared by the generalisers: start, goal and via-points.

Start, goal and via-points come from the config node ``generaliser`` (keys ``start``, ``goal``,
``via_points``) in the dataset's own units, so a bad value is reported under that key.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfdkit.errors import ConfigError


def check_point(name: str, key: str, value: object, n_dims: int) -> np.ndarray:
    """``value`` as a finite ``(n_dims,)`` float array; anything else raises ConfigError.

    Args:
        name: the generaliser's registry name, for the message.
        key: the config key (``"start"``, ``"goal"``, ``"via_points[2]"``).
    """
    try:
        point = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as err:
        raise ConfigError(
            f"generaliser '{name}': {key} = {value!r} is not a list of numbers; "
            f"give {n_dims} coordinates in dataset units"
        ) from err
    if point.shape != (n_dims,):
        raise ConfigError(
            f"generaliser '{name}': {key} has {point.size} coordinates but the trajectory is "
            f"{n_dims}D; give [{', '.join(['x', 'y', 'z'][:n_dims])}] in dataset units"
        )
    if not np.isfinite(point).all():
        raise ConfigError(
            f"generaliser '{name}': {key} = {point.tolist()} contains NaN or inf; "
            "give finite coordinates in dataset units"
        )
    return point


def check_via_points(
    name: str, via_points: Sequence[object], n_dims: int, start: np.ndarray, goal: np.ndarray
) -> list[np.ndarray]:
    """Validated via-points; one equal to its predecessor (or to start/goal) raises.

    Consecutive equal anchors would ask one piece of the trajectory to start and end at the same
    point, which no map of an open piece can do.
    """
    points = [check_point(name, f"via_points[{i}]", v, n_dims) for i, v in enumerate(via_points)]
    if not points:
        return points
    anchors = [start, *points, goal]
    labels = ["start", *[f"via_points[{i}]" for i in range(len(points))], "goal"]
    scale = max(float(np.max(np.abs(np.stack(anchors)))), 1.0)
    for i in range(1, len(anchors)):
        if np.linalg.norm(anchors[i] - anchors[i - 1]) <= 1e-12 * scale:
            raise ConfigError(
                f"generaliser '{name}': {labels[i]} = {anchors[i].tolist()} repeats "
                f"{labels[i - 1]}; consecutive anchors (start, via-points, goal) must differ. "
                "Remove the duplicate via-point"
            )
    return points


def via_point_indices(positions: np.ndarray, via_points: Sequence[np.ndarray]) -> np.ndarray:
    """Indices ``0 < i_1 < ... < i_k < n_points - 1`` of the points nearest the via-points.

    Minimises the summed distance from each via-point to its trajectory point under the order
    constraint (dynamic programming, ``O(n_points * k)``), so the trajectory visits the
    via-points in the order given.

    Args:
        positions: ``(n_points, n_dims)`` trajectory, in the same units as ``via_points``.
        via_points: ``k`` points ``(n_dims,)``.

    Returns:
        ``(k,)`` int array.
    """
    n_points, n_via = positions.shape[0], len(via_points)
    if n_points < n_via + 2:
        raise ConfigError(
            f"{n_via} via-points need a trajectory of at least {n_via + 2} points, "
            f"got {n_points}; resample the trajectory more densely"
        )
    distances = np.linalg.norm(positions[None, :, :] - np.stack(via_points)[:, None, :], axis=2)
    cost = np.full((n_via, n_points), np.inf)
    back = np.zeros((n_via, n_points), dtype=int)
    for j in range(n_via):
        low, high = j + 1, n_points - 1 - (n_via - j)  # room for the other via-points
        if j == 0:
            cost[0, low : high + 1] = distances[0, low : high + 1]
            continue
        previous = cost[j - 1, :high]  # best predecessor strictly before each index
        running = np.minimum.accumulate(previous)
        changed = np.r_[True, running[1:] < running[:-1]]
        best_index = np.maximum.accumulate(np.where(changed, np.arange(high), 0))
        cost[j, low : high + 1] = distances[j, low : high + 1] + running[low - 1 : high]
        back[j, low : high + 1] = best_index[low - 1 : high]
    indices = np.empty(n_via, dtype=int)
    indices[-1] = int(np.argmin(cost[-1]))
    for j in range(n_via - 1, 0, -1):
        indices[j - 1] = back[j, indices[j]]
    return indices
