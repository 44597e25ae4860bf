"""Scoring a run: how long generation and generalisation take, and every score of
``metrics.json``, computed through the ``METRICS`` registry.

Timings are medians over repeated calls (:func:`median_ms`); scores are means over the
reference demonstrations (:func:`score`). The generaliser is scored against the trajectory it
adapted (shape kept: DCA, Procrustes) and the task it was given (start, goal, via-points).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

import numpy as np

from lfdkit.metrics.channels import ChannelMetric
from lfdkit.registry import METRICS
from lfdkit.task import Task
from lfdkit.types import Demonstration

T = TypeVar("T")


def median_ms(call: Callable[[], T], repeats: int) -> tuple[float, T]:
    """``(median wall time of `repeats` calls of `call` in ms, the last call's result)``."""
    durations = []
    result: T | None = None
    for _ in range(max(int(repeats), 1)):
        started = time.perf_counter()
        result = call()
        durations.append(time.perf_counter() - started)
    return 1000.0 * float(np.median(durations)), result  # type: ignore[return-value]


def score(
    metrics: Mapping[str, Callable[[np.ndarray, np.ndarray], float]],
    candidate: np.ndarray,
    references: Sequence[np.ndarray] | np.ndarray,
) -> dict[str, float]:
    """Each metric's mean over ``references`` ``(k, n, d)`` of ``candidate`` ``(m, d)``
    (the position metrics: channel metrics are scored by :func:`score_channels`)."""
    return {
        name: float(np.mean([metric(candidate, reference) for reference in references]))
        for name, metric in metrics.items()
        if not isinstance(metric, ChannelMetric)
    }


def channel_metrics(
    metrics: Mapping[str, Callable[[np.ndarray, np.ndarray], float]],
) -> dict[str, ChannelMetric]:
    """The channel metrics (:mod:`lfdkit.metrics.channels`): those of ``metrics``, and every
    registered one besides."""
    chosen = {name: m for name, m in metrics.items() if isinstance(m, ChannelMetric)}
    for name in METRICS.names():
        if name not in chosen and isinstance(metric := METRICS.build(name), ChannelMetric):
            chosen[name] = metric
    return chosen


def score_channels(
    metrics: Mapping[str, Callable[[np.ndarray, np.ndarray], float]],
    candidate: Demonstration,
    references: Sequence[Demonstration],
) -> dict[str, float]:
    """Each channel metric's mean over ``references`` of ``candidate``, for the channels that
    ``candidate`` and every reference carry (:func:`channel_metrics`)."""
    scores = {}
    for name, metric in channel_metrics(metrics).items():
        sides = [candidate, *references]
        if references and all(getattr(d, metric.channel) is not None for d in sides):
            made = metric.of(candidate)
            scores[name] = float(np.mean([metric(made, metric.of(r)) for r in references]))
    return scores


def score_generalisation(generalised: np.ndarray, base: np.ndarray, task: Task) -> dict[str, Any]:
    """How well ``generalised`` ``(n, d)`` keeps the shape of ``base`` (the trajectory it
    adapted) and meets ``task``: ``dca``, ``procrustes``, ``start_error``, ``goal_error`` and,
    with via-points, ``via_point_error`` (the largest distance of a via-point to the path)."""
    scores: dict[str, Any] = {
        "dca": METRICS.build("dca")(generalised, base),
        "procrustes": METRICS.build("procrustes")(generalised, base),
        "start_error": METRICS.build("start_error")(generalised, task.start[None]),
        "goal_error": METRICS.build("goal_error")(generalised, task.goal[None]),
    }
    if task.via_points:
        distances = [np.min(np.linalg.norm(generalised - v, axis=1)) for v in task.via_points]
        scores["via_point_error"] = float(np.max(distances))
    return scores
