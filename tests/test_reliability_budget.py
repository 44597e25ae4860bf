"""Fault: config values that ask for more memory or simulated time than a run can have. Each
is refused where the plugin is built or the motion planned, before anything is allocated,
with the estimate and the key to change."""

from __future__ import annotations

import numpy as np
import pytest

from lfdkit import Pipeline, budget
from lfdkit.errors import ConfigError
from lfdkit.registry import ALL
from lfdkit.robots._drawing import distance_to_polyline
from lfdkit.types import Demonstration

SEVEN = Demonstration(
    np.column_stack([np.linspace(0, 40, 50), np.linspace(0, 80, 50) ** 0.5]), np.linspace(0, 2, 50)
)


@pytest.mark.parametrize(
    ("kind", "name", "params", "needle"),
    [
        (
            "learner",
            "gan",
            {"width": 10**5, "depth": 2},
            "lower learner.width, n_points or batch_size",
        ),
        ("learner", "gan", {"n_points": 10**6}, "learner 'gan' needs about"),
        ("learner", "gan", {"batch_size": 10**9}, "GiB of memory, more than the"),
        ("learner", "mean", {"n_points": 10**12}, "lower learner.n_points"),
        ("filter", "resample", {"n_points": 10**12}, "preprocess.filters.resample.n_points"),
        ("dataset", "handwriting", {"n_points": 10**11}, "dataset.n_points or dataset.n_demos"),
        ("representation", "bezier", {"degree": 10**12}, "representation 'bezier' needs"),
    ],
)
def test_sizes_that_cannot_fit_are_refused_when_built(
    kind: str, name: str, params: dict, needle: str
) -> None:
    with pytest.raises(ConfigError, match="memory") as caught:
        ALL[kind].build(name, params)
    assert needle in str(caught.value)


@pytest.mark.parametrize(("robot", "speed"), [("kinematic", 1e-7), ("ur5e", 1e-5)])
def test_a_drawing_too_slow_to_simulate_is_refused_before_it_starts(
    robot: str, speed: float
) -> None:
    built = ALL["robot"].build(robot, {"max_speed": speed})
    with pytest.raises(ConfigError, match=r"would simulate .* s of motion, more than the 600 s"):
        built.execute(SEVEN)  # before any waypoint is made, and before the simulator is built
    assert getattr(built, "_sim", None) is None


def test_the_slow_robot_is_refused_in_a_whole_run(cfg) -> None:
    overrides = ["learner=mean", "generaliser=none", "preprocess=planar", "robot=kinematic"]
    pipeline = Pipeline.from_config(cfg(*overrides, "robot.max_speed=1e-7", "timing_repeats=1"))
    with pytest.raises(ConfigError, match="raise robot.max_speed or lower robot.scale"):
        pipeline.run()


def test_distance_to_a_polyline_is_exact(rng: np.random.Generator) -> None:
    for n_points in (2, 3, 50, 400):
        polyline = np.cumsum(rng.normal(size=(n_points, 3)), axis=0)
        points = polyline[rng.integers(0, n_points, 300)] + rng.normal(0, 2.0, (300, 3))
        starts, segments = polyline[:-1], np.diff(polyline, axis=0)
        block = points[:, None] - starts[None]
        along = np.clip(np.sum(block * segments, 2) / np.sum(segments**2, 1), 0, 1)
        brute = np.sqrt(np.min(np.sum((block - along[..., None] * segments) ** 2, 2), 1))
        np.testing.assert_allclose(distance_to_polyline(points, polyline), brute, atol=1e-12)


def test_progress_yields_every_item() -> None:
    assert list(budget.progress(range(5), 5, "test", "step")) == [0, 1, 2, 3, 4]
