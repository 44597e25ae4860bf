"""Path timing: how fast a path in metres can be drawn, and where the pen is at each tick.

Shared by the drawing robots (:mod:`lfdkit.robots._drawing`, the static plan) and the online
re-planners (:mod:`lfdkit.generalisers.replan`, the timing re-done every tick): the arc length
of a path, its fastest rest-to-rest speed profile within a speed and an acceleration limit, the
distance along it at every control tick, and the waypoints of a timed path.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

#: ``max_speed``: as fast as the limits allow; ``demonstration``: the trajectory's own stamps.
Timing = Literal["max_speed", "demonstration"]


def arc_length(points: np.ndarray) -> np.ndarray:
    """``(n,)`` cumulative path length of ``points`` ``(n, d)``."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def interpolate(query: np.ndarray, knots: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``points`` ``(n, d)`` at ``knots`` ``(n,)`` (increasing) linearly interpolated at
    ``query`` ``(m,)``: ``(m, d)``."""
    return np.stack([np.interp(query, knots, points[:, k]) for k in range(points.shape[1])], 1)


def speed_profile(
    points: np.ndarray, max_speed: float, max_acceleration: float, spacing: float = 5e-4
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fastest rest-to-rest speed along the path ``points`` ``(n, 3)`` m within the limits.

    The path is resampled every ``spacing`` m. The speed is at most ``max_speed``, at most
    ``sqrt(max_acceleration / curvature)`` in bends (curvature taken over about 2 mm, so noise
    does not stall the pen), and changes along the path by at most ``max_acceleration``
    (forward and backward passes).

    Returns ``(distance along the path (k,) m, speed there (k,) m/s, samples (k, 3) m)``.
    """
    progress = arc_length(points)
    n_samples = int(np.clip(np.ceil(progress[-1] / spacing), 2, 20000)) + 1
    along = np.linspace(0.0, progress[-1], n_samples)
    samples = interpolate(along, progress, points)
    step = along[1]
    offset = max(1, int(round(5e-4 / step)))
    index = np.arange(n_samples)
    ahead, behind = np.minimum(index + offset, n_samples - 1), np.maximum(index - offset, 0)
    tangents = samples[ahead] - samples[behind]
    tangents /= np.maximum(np.linalg.norm(tangents, axis=1, keepdims=True), 1e-12)
    turning = np.linalg.norm(tangents[ahead] - tangents[behind], axis=1)
    curvature = turning / ((ahead - behind) * step)
    speed = np.minimum(max_speed, np.sqrt(max_acceleration / np.maximum(curvature, 1e-12)))
    speed[0] = speed[-1] = 0.0
    for k in range(1, n_samples):
        speed[k] = min(speed[k], np.sqrt(speed[k - 1] ** 2 + 2.0 * max_acceleration * step))
    for k in range(n_samples - 2, -1, -1):
        speed[k] = min(speed[k], np.sqrt(speed[k + 1] ** 2 + 2.0 * max_acceleration * step))
    return along, speed, samples


def sample_progress(
    along: np.ndarray, speed: np.ndarray, rate_hz: float
) -> tuple[np.ndarray, np.ndarray]:
    """Distance along the path every ``1 / rate_hz`` s for the speed profile ``speed`` at
    ``along`` (constant acceleration between knots, so ramps stay exact between samples).

    Returns ``(sample_times (m,) s, distance (m,) m)``.
    """
    durations = 2.0 * np.diff(along) / (speed[1:] + speed[:-1])
    elapsed = np.concatenate([[0.0], np.cumsum(durations)])
    n_steps = max(int(np.ceil(elapsed[-1] * rate_hz - 1e-9)), 1)
    sample_times = np.arange(n_steps + 1) / rate_hz
    knot = np.clip(np.searchsorted(elapsed, sample_times, side="right") - 1, 0, len(along) - 2)
    since = np.clip(sample_times - elapsed[knot], 0.0, durations[knot])
    acceleration = (speed[knot + 1] - speed[knot]) / durations[knot]
    distance = along[knot] + speed[knot] * since + 0.5 * acceleration * since**2
    return sample_times, np.minimum(distance, along[-1])


def time_path(
    points: np.ndarray,
    times: np.ndarray,
    rate_hz: float,
    max_speed: float,
    max_acceleration: float,
    timing: Timing = "max_speed",
) -> tuple[np.ndarray, np.ndarray]:
    """Time ``points`` ``(n, 3)`` metres for the robot and sample them every ``1 / rate_hz`` s.

    ``max_speed``: as fast as :func:`speed_profile` allows. ``demonstration``: the
    trajectory's own time stamps ``times`` ``(n,)``, slowed down uniformly where they would
    exceed ``max_speed`` (never sped up).

    Returns ``(sample_times (m,) s from 0, waypoints (m, 3) metres)``; the last waypoint is the
    path's end.
    """
    if timing == "max_speed":
        along, speed, samples = speed_profile(points, max_speed, max_acceleration)
        sample_times, distance = sample_progress(along, speed, rate_hz)
        return sample_times, interpolate(distance, along, samples)
    elapsed = np.asarray(times, dtype=float) - float(times[0])
    speeds = np.linalg.norm(np.diff(points, axis=0), axis=1) / np.diff(elapsed)
    elapsed = elapsed * max(1.0, float(speeds.max()) / max_speed)
    n_steps = max(int(np.ceil(elapsed[-1] * rate_hz - 1e-9)), 1)
    sample_times = np.arange(n_steps + 1) / rate_hz
    return sample_times, interpolate(np.minimum(sample_times, elapsed[-1]), elapsed, points)
