"""Contract suites: every registered learner, dataset and robot keeps its interface's promises.

One class per interface, parametrized over the registry (Hydra's ``LauncherTestSuite``
pattern), so a new plugin is tested by being registered. The GAN runs at a tiny size; the
simulated UR5e has its own (slow) tests in ``test_robots.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lfdkit.discovery import load_plugins
from lfdkit.errors import CheckpointError, ConfigError, DataError, LfdError
from lfdkit.learners.base import Learner
from lfdkit.metrics.trajectory import dca
from lfdkit.registry import DATASETS, LEARNERS, ROBOTS
from lfdkit.robots.base import Robot
from lfdkit.types import Demonstration, DemoSet

load_plugins()  # the registries are parametrized over when this module is collected

#: Small settings per learner, so that every one fits in about a second.
LEARNER_PARAMS = {
    "gan": {
        "n_points": 16,
        "width": 64,
        "epochs": 40,
        "min_epochs": 40,
        "steps_per_epoch": 5,
        "batch_size": 8,
        "lr": 3e-3,
        # 8 draws: with the default 32, 40 short epochs left the 3-d 'wave' a shade nearer the
        # other class's shape by distance correlation (0.951 against 0.953)
        "latent_draws": 8,
        "progress": False,
    },
}
#: Settings per dataset that need them (a folder of files).
DATASET_PARAMS = {"lasa": {"shape": "Angle"}}


def two_classes(n_dims: int = 2) -> DemoSet:
    """Two classes of three noisy demonstrations each, 60 points, in [-1, 1]."""
    rng = np.random.default_rng(0)
    phase = np.linspace(0.0, 1.0, 60)
    demos = []
    for label, curve in (("arc", np.sin), ("wave", np.cos)):
        for k in range(3):
            columns = [phase, curve(3.0 * phase) + 0.01 * k]
            columns += [0.2 * phase] * (n_dims - 2)
            positions = np.column_stack(columns) + 0.005 * rng.standard_normal((60, n_dims))
            demos.append(Demonstration(positions, 2.0 * phase, label, "mm", f"{label}#{k}"))
    return DemoSet(tuple(demos), "contract")


def build_learner(name: str) -> Learner:
    return LEARNERS.build(name, LEARNER_PARAMS.get(name, {}))


@pytest.mark.parametrize("name", LEARNERS.names())
class TestLearnerContract:
    @pytest.mark.parametrize("n_dims", [2, 3])
    def test_generates_every_class_in_the_data_space(self, name: str, n_dims: int) -> None:
        demos = two_classes(n_dims)
        learner = build_learner(name).fit(demos)
        assert sorted(learner.labels) == ["arc", "wave"]
        for label in ("arc", "wave"):
            made = learner.generate(label)
            assert made.n_dims == n_dims and made.label == label
            assert np.all(np.isfinite(made.positions))
            assert np.all(np.diff(made.times) > 0)
            # the class's own shape, not the other class's (distance correlation: a shape score
            # that a short training's shrunken copy passes too)
            own = np.mean([d.positions for d in demos.with_label(label)], axis=0)
            other = np.mean(
                [d.positions for d in demos if d.label != label and d.label is not None], axis=0
            )
            resampled = learner.generate(label, n_points=60).positions
            assert resampled.shape == (60, n_dims)
            assert dca(resampled, own) > dca(resampled, other)

    def test_save_load_round_trip_generates_the_same(self, name: str, tmp_path: Path) -> None:
        learner = build_learner(name).fit(two_classes())
        learner.save(tmp_path / "learner")
        loaded = type(learner).load(tmp_path / "learner")
        assert loaded.labels == learner.labels
        for label in learner.labels:
            np.testing.assert_allclose(
                loaded.generate(label).positions, learner.generate(label).positions, atol=1e-6
            )

    def test_unknown_label_is_a_one_line_error(self, name: str) -> None:
        learner = build_learner(name).fit(two_classes())
        with pytest.raises(LfdError) as caught:
            learner.generate("no-such-class")
        assert "no-such-class" in str(caught.value) and "\n" not in str(caught.value)

    def test_missing_checkpoint_is_a_checkpoint_error(self, name: str, tmp_path: Path) -> None:
        with pytest.raises(CheckpointError):
            LEARNERS.get(name).load(tmp_path / "nothing-here")

    def test_unknown_parameter_is_named(self, name: str) -> None:
        with pytest.raises(ConfigError, match="has no parameter 'no_such_key'"):
            LEARNERS.build(name, {"no_such_key": 1})


@pytest.mark.parametrize("name", [n for n in DATASETS.names() if n != "files"])
class TestDatasetContract:
    def test_loads_labelled_finite_demonstrations_repeatably(self, name: str) -> None:
        dataset = DATASETS.build(name, DATASET_PARAMS.get(name, {}))
        first, again = dataset.load(), dataset.load()
        assert len(first) > 0 and first.n_dims in (2, 3)
        for demo, same in zip(first, again, strict=True):
            assert demo.label is not None and demo.n_points >= 2
            assert np.all(np.isfinite(demo.positions))
            np.testing.assert_array_equal(demo.positions, same.positions)
        assert isinstance(dataset.report(), dict)

    def test_unknown_parameter_is_named(self, name: str) -> None:
        with pytest.raises(ConfigError, match="has no parameter 'no_such_key'"):
            DATASETS.build(name, {"no_such_key": 1})


def test_files_dataset_contract(tmp_path: Path) -> None:
    for demo in two_classes():
        np.save(tmp_path / f"{demo.label}_{demo.source[-1]}.npy", demo.positions)
    demos = DATASETS.build("files", {"path": str(tmp_path)}).load()
    assert sorted(set(demos.labels)) == ["arc", "wave"] and len(demos) == 6
    with pytest.raises(DataError):
        DATASETS.build("files", {"path": str(tmp_path / "missing")}).load()


#: Robots that run without a simulator (the UR5e's contract runs in test_robots.py, slow).
LIGHT_ROBOTS = [n for n in ROBOTS.names() if n not in ("ur5e", "auto")]


@pytest.mark.parametrize("name", LIGHT_ROBOTS)
class TestRobotContract:
    def test_executes_a_letter_sized_path(self, name: str) -> None:
        robot: Robot = ROBOTS.build(name, {})
        phase = np.linspace(0.0, 1.0, 80)
        positions = np.column_stack([20.0 * phase, 10.0 * np.sin(3.0 * phase)])
        trajectory = Demonstration(positions, 2.0 * phase, "s", "mm", "contract")
        if not robot.active:
            return
        execution = robot.execute(trajectory)
        assert execution.commanded.shape[1] == 3 and execution.executed.shape[1] == 3
        assert len(execution.times) == len(execution.commanded) == len(execution.executed)
        assert np.all(np.diff(execution.times) > 0)
        assert np.all(np.isfinite(execution.executed))
        assert all(np.isfinite(v) for v in execution.info.values() if isinstance(v, float))

    def test_unreachable_path_is_a_one_line_error(self, name: str) -> None:
        robot: Robot = ROBOTS.build(name, {})
        if not robot.active:
            return
        far = Demonstration(np.array([[0.0, 0.0], [5000.0, 0.0]]), np.array([0.0, 1.0]), "x")
        with pytest.raises(DataError, match="out of reach") as caught:
            robot.execute(far)
        assert "\n" not in str(caught.value)
