"""DMP, ProMP and GMR baselines (learners and generalisers) on LASA shapes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from lfdkit.datasets.lasa import LasaDataset
from lfdkit.errors import CheckpointError, ConfigError
from lfdkit.generalisers.affine import AffineGeneraliser
from lfdkit.generalisers.dmp import DmpGeneraliser
from lfdkit.generalisers.promp import PrompGeneraliser
from lfdkit.learners.dmp import DmpLearner
from lfdkit.learners.gmr import GmrLearner
from lfdkit.learners.promp import PrompLearner
from lfdkit.metrics.trajectory import mse, procrustes
from lfdkit.primitives import promp_mean, promp_weights
from lfdkit.registry import GENERALISERS, LEARNERS
from lfdkit.task import Task
from lfdkit.types import DemoSet

pytest.importorskip(
    "movement_primitives", reason="baselines extra: pip install 'lfdkit[baselines]'"
)
pytest.importorskip("gmr", reason="baselines extra: pip install 'lfdkit[baselines]'")

#: Keys of a config node the pipeline reads itself.
RESERVED = {"name", "plugins", "checkpoint", "start", "goal", "via_points"}


@pytest.fixture(scope="module")
def sshape() -> DemoSet:
    return LasaDataset(shape="Sshape").load()


@pytest.fixture(scope="module")
def two_shapes() -> DemoSet:
    return LasaDataset(shape=["Sshape", "GShape"], demos=[0, 1, 2]).load()


def demo_mean(demos: DemoSet) -> np.ndarray:
    return demos.stack().mean(axis=0)


def test_dmp_learner_reproduces_the_demonstrations(sshape: DemoSet) -> None:
    learner = DmpLearner().fit(sshape)
    generated = learner.generate()
    assert generated.positions.shape == (1000, 2)
    assert generated.label == "Sshape" and generated.units == "lasa"
    np.testing.assert_allclose(generated.start, demo_mean(sshape)[0], atol=1e-12)
    assert np.linalg.norm(generated.goal - demo_mean(sshape)[-1]) < 0.1  # within 0.2% of size
    assert mse(generated.positions, demo_mean(sshape)) < 0.2  # lasa units^2, shape ~50 wide
    # One demonstration is imitated closely; a generic line is not.
    single = DmpLearner().fit(sshape.replace([sshape[3]])).generate()
    assert mse(single.positions, sshape[3].positions) < 0.3
    assert mse(single.positions, np.linspace(sshape[3].start, sshape[3].goal, 1000)) > 100
    assert learner.report()["library"].startswith("movement_primitives 0.")


def test_promp_learner_generates_the_mean_weights(sshape: DemoSet) -> None:
    learner = PrompLearner(n_weights_per_dim=30).fit(sshape)
    generated = learner.generate(n_points=500)
    weights = np.mean([promp_weights(d.times, d.positions, 30, 1e-8) for d in sshape], axis=0)
    expected = promp_mean(weights, 2, np.linspace(0, 1, 500))
    np.testing.assert_allclose(generated.positions, expected, atol=1e-9)
    assert mse(generated.positions, demo_mean(sshape)) < 0.01
    assert generated.times[-1] == pytest.approx(np.mean([d.times[-1] for d in sshape]))


def test_gmr_learner_regresses_the_mean_and_is_seeded(sshape: DemoSet) -> None:
    few = sshape.replace(sshape.demos[:3])
    first = GmrLearner(n_components=10, max_samples_per_demo=120, seed=3).fit(few)
    second = GmrLearner(n_components=10, max_samples_per_demo=120, seed=3).fit(few)
    generated = first.generate()
    np.testing.assert_array_equal(generated.positions, second.generate().positions)
    assert mse(generated.positions, demo_mean(few)) < 2.0
    assert first.report()["library"].startswith("gmr ")


@pytest.mark.parametrize(
    "learner",
    [
        DmpLearner(n_weights_per_dim=10),
        PrompLearner(n_weights_per_dim=12),
        GmrLearner(n_components=4, max_samples_per_demo=60),
    ],
    ids=["dmp", "promp", "gmr"],
)
def test_checkpoint_round_trip_per_label(learner, two_shapes: DemoSet, tmp_path: Path) -> None:
    learner.fit(two_shapes)
    assert learner.labels == ["Sshape", "GShape"]
    learner.save(tmp_path / "ckpt")
    loaded = type(learner).load(tmp_path / "ckpt")
    assert loaded.labels == learner.labels
    for label in learner.labels:
        np.testing.assert_array_equal(
            loaded.generate(label, n_points=80).positions, learner.generate(label, 80).positions
        )
    # Each label has its own model: the two shapes differ.
    assert mse(learner.generate("Sshape").positions, learner.generate("GShape").positions) > 10
    with pytest.raises(ConfigError, match="labels learnt"):
        learner.generate("Zshape")
    other = DmpLearner if not isinstance(learner, DmpLearner) else PrompLearner
    with pytest.raises(CheckpointError, match="holds learner"):
        other.load(tmp_path / "ckpt")


@pytest.mark.parametrize(
    ("registry", "name", "params", "message"),
    [
        (LEARNERS, "dmp", {"n_weights_per_dim": 1}, "n_weights_per_dim"),
        (LEARNERS, "dmp", {"alpha_y": -1.0}, "alpha_y"),
        (LEARNERS, "promp", {"regularization": -1.0}, "regularization"),
        (LEARNERS, "gmr", {"n_components": 0}, "n_components"),
        (GENERALISERS, "promp", {"prior_std": 0.0}, "prior_std"),
        (GENERALISERS, "dmp", {"beta_y": 0.0}, "beta_y"),
    ],
)
def test_bad_parameters_are_named(registry, name: str, params: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        registry.build(name, params)


@pytest.mark.parametrize(
    ("group", "name"),
    [
        ("learner", "dmp"),
        ("learner", "promp"),
        ("learner", "gmr"),
        ("generaliser", "affine"),
        ("generaliser", "dmp"),
        ("generaliser", "promp"),
    ],
)
def test_config_files_build(group: str, name: str) -> None:
    from lfdkit.config import compose

    registry = LEARNERS if group == "learner" else GENERALISERS
    node = OmegaConf.to_container(compose([f"{group}={name}"])[group])
    assert node["name"] == name
    registry.build(name, {k: v for k, v in node.items() if k not in RESERVED})


def test_dmp_generaliser_moves_start_and_goal(sshape: DemoSet) -> None:
    trajectory = sshape[0]
    same = DmpGeneraliser().generalise(trajectory, Task(trajectory.start, trajectory.goal))
    assert procrustes(same.positions, trajectory.positions) < 0.02
    start, goal = np.array([-60.0, 80.0]), np.array([40.0, -30.0])
    moved = DmpGeneraliser().generalise(trajectory, Task(start, goal)).positions
    np.testing.assert_allclose(moved[0], start, atol=1e-12)
    assert np.linalg.norm(moved[-1] - goal) < 0.01 * np.linalg.norm(goal - start)
    # The paper's point (Table 2): a DMP bends the shape where the affine map keeps it.
    affine = (
        AffineGeneraliser(off_chord="scaled").generalise(trajectory, Task(start, goal)).positions
    )
    assert procrustes(moved, trajectory.positions) > 0.3
    assert procrustes(affine, trajectory.positions) < 1e-9
    with pytest.raises(ConfigError, match="cannot pass through via-points"):
        DmpGeneraliser().generalise(trajectory, Task(start, goal, [np.zeros(2)]))


def test_promp_generaliser_conditions_exactly(sshape: DemoSet) -> None:
    trajectory = sshape[0]
    start, goal, via = np.array([-60.0, 80.0]), np.array([40.0, -30.0]), np.array([0.0, 10.0])
    generaliser = PrompGeneraliser()
    result = generaliser.generalise(trajectory, Task(start, goal, [via]), demos=sshape).positions
    np.testing.assert_allclose(result[[0, -1]], [start, goal], atol=1e-9)
    assert np.min(np.linalg.norm(result - via, axis=1)) < 1e-9
    assert generaliser.report()["n_demos"] == 7
    # Its own start and goal leave the trajectory's ProMP fit (nearly) unchanged.
    same = generaliser.generalise(trajectory, Task(trajectory.start, trajectory.goal), demos=sshape)
    assert mse(same.positions, trajectory.positions) < 0.01
    # Without demonstrations the isotropic prior alone still conditions exactly.
    alone = PrompGeneraliser().generalise(trajectory, Task(start, goal)).positions
    np.testing.assert_allclose(alone[[0, -1]], [start, goal], atol=1e-9)
    with pytest.raises(ConfigError, match="goal .* NaN"):
        generaliser.generalise(trajectory, Task(start, [np.nan, 0.0]), demos=sshape)
