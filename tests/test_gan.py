"""The ``gan`` learner: configuration, training loop, checkpoints, pipeline hooks and quality.

Unit tests train for real with the ``gan_fast`` preset (seconds). The quality tests (slow) train
the default learner on the handwriting '7' and on LASA shapes and compare it with the ``mean``
learner on held-out clean demonstrations.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from lfdkit.config import compose, config_dir, to_plain
from lfdkit.errors import CheckpointError, ConfigError, DataError
from lfdkit.learners.gan import GanLearner, training
from lfdkit.learners.gan.config import GanConfig
from lfdkit.pipeline import Pipeline
from lfdkit.registry import DATASETS, LEARNERS
from lfdkit.types import Demonstration, DemoSet

FAST = yaml.safe_load((config_dir() / "experiment" / "gan_fast.yaml").read_text())["learner"]


def fast_learner(**overrides: Any) -> GanLearner:
    return LEARNERS.build("gan", {**FAST, **overrides})


@pytest.fixture(scope="module")
def sevens() -> DemoSet:
    return DATASETS.build("handwriting", {"shape": "7", "n_demos": 5, "n_points": 300}).load()


@pytest.fixture(scope="module")
def fitted(sevens: DemoSet) -> GanLearner:
    return fast_learner().fit(sevens)


def test_config_file_lists_every_parameter() -> None:
    node = to_plain(compose(["learner=gan"]).learner)
    node.pop("name")
    learner = LEARNERS.build("gan", node)
    assert learner.params == node


@pytest.mark.parametrize(
    "key,value",
    [("beta", 1.5), ("gamma", 0.0), ("n_points", 3), ("ema_decay", 1.0), ("alpha_jerk", -1.0)],
)
def test_out_of_range_values_name_the_key(key: str, value: Any) -> None:
    with pytest.raises(ConfigError, match=f"learner 'gan': {key}"):
        LEARNERS.build("gan", {key: value})


def test_generates_in_the_input_space(fitted: GanLearner, sevens: DemoSet) -> None:
    made = fitted.generate()
    assert made.positions.shape == (300, 2) and made.label == "7" and made.units == "mm"
    assert made.times[-1] == pytest.approx(np.mean([d.times[-1] for d in sevens]))
    # The learner's own normalisation is undone: the trajectory lies where the demos lie.
    points = np.concatenate([d.positions for d in sevens])
    low, high = points.min(0), points.max(0)
    margin = 0.25 * (high - low)
    assert np.all(made.positions >= low - margin) and np.all(made.positions <= high + margin)
    assert fitted.generate("7", n_points=1000).positions.shape == (1000, 2)


def test_generate_batch(sevens: DemoSet) -> None:
    learner = fast_learner(latent_dim=4).fit(sevens)
    batch = learner.generate_batch("7", 1000, n_points=50, seed=3)
    assert batch.shape == (1000, 50, 2)
    assert np.std(batch[:, 10, 0]) > 0  # distinct latent vectors, distinct trajectories
    np.testing.assert_array_equal(batch, learner.generate_batch("7", 1000, n_points=50, seed=3))
    template = learner.generate_batch("7", 2, n_points=50, seed=None)
    np.testing.assert_allclose(template[0], learner.generate("7", n_points=50).positions)
    with pytest.raises(ConfigError, match="has not learnt label 'Z'"):
        learner.generate("Z")


def test_seeded_training_is_repeatable(sevens: DemoSet, fitted: GanLearner) -> None:
    again = fast_learner().fit(sevens).generate().positions
    np.testing.assert_array_equal(again, fitted.generate().positions)
    other = fast_learner(seed=1).fit(sevens).generate().positions
    assert not np.allclose(other, again)


def test_torch_backend_trains_like_the_numba_kernel(sevens: DemoSet) -> None:
    """The path CUDA tensors take, run on CPU tensors: the same training, up to rounding."""
    with_torch = fast_learner(epochs=5, backend="torch").fit(sevens).generate().positions
    with_numba = fast_learner(epochs=5, backend="numba").fit(sevens).generate().positions
    scale = np.ptp(with_numba, axis=0).max()
    np.testing.assert_allclose(with_torch, with_numba, atol=1e-4 * scale)


def test_checkpoint_round_trip(fitted: GanLearner, tmp_path: Path) -> None:
    fitted.save(tmp_path / "learner")
    loaded = GanLearner.load(tmp_path / "learner")
    assert loaded.labels == ["7"] and loaded.params == fitted.params
    np.testing.assert_array_equal(
        loaded.generate(n_points=123).positions, fitted.generate(n_points=123).positions
    )
    assert loaded.report()["epochs"] == fitted.report()["epochs"]


def test_loading_something_else_fails_clearly(tmp_path: Path, fitted: GanLearner) -> None:
    with pytest.raises(CheckpointError, match="cannot read a 'gan' checkpoint"):
        GanLearner.load(tmp_path)
    LEARNERS.build("mean").fit(DATASETS.build("lasa", {}).load()).save(tmp_path / "mean")
    with pytest.raises(CheckpointError, match="holds learner 'mean'.*learner=mean"):
        GanLearner.load(tmp_path / "mean")
    fitted.save(tmp_path / "gan")
    (tmp_path / "gan" / "gan.pt").write_bytes(b"not a torch file")
    with pytest.raises(CheckpointError, match="cannot read the GAN weights"):
        GanLearner.load(tmp_path / "gan")


def test_one_model_holds_several_classes() -> None:
    demos = DATASETS.build("handwriting", {"shape": ["7", "L", "S"], "n_points": 300}).load()
    learner = fast_learner(epochs=60, steps_per_epoch=5, width=256).fit(demos)
    assert learner.labels == ["7", "L", "S"]
    from lfdkit.metrics.trajectory import dtw

    for label in learner.labels:
        made = learner.generate(label).positions
        own = np.mean([dtw(made, d.positions) for d in demos.with_label(label)])
        others = [
            np.mean([dtw(made, d.positions) for d in demos.with_label(other)])
            for other in learner.labels
            if other != label
        ]
        assert own < 0.5 * min(others), label


def _trainer(data: Any, labels: Any, n_classes: int, **params: Any) -> training._Trainer:
    from lfdkit.learners.gan.networks import Discriminator, Generator

    cfg = GanConfig(**{"width": 64, "batch_size": 32, "latent_dim": 2, **params})
    n_points, n_dims = data.shape[1:]
    generator = Generator(n_classes, cfg.latent_dim, n_points, n_dims, cfg.width, cfg.depth)
    discriminator = Discriminator(n_classes, n_points, n_dims, cfg.width, cfg.depth)
    return training._Trainer(generator, discriminator, data, labels, n_classes, cfg, 0.0)


def _two_modes(n: int = 40, n_points: int = 16) -> Any:
    """``n`` trajectories: half an arc above a chord, half the mirror arc below it."""
    import torch

    t = torch.linspace(0.0, 1.0, n_points)
    arc = torch.stack([t, torch.sin(torch.pi * t)], dim=1)
    sign = torch.tensor([1.0, -1.0]).repeat(n // 2)
    return arc[None] * torch.stack([torch.ones(n), sign], dim=1)[:, None, :]


def test_the_discriminator_tells_a_constant_generator_from_two_modes() -> None:
    """The adversary sees what the losses do not: a generator stuck at one trajectory (the
    modes' mean, which DILATE towards random demos pulls it to) is told apart from data drawn
    along two paths, by the clean accuracy the stop rule watches."""
    import torch

    torch.manual_seed(0)
    data = _two_modes()
    trainer = _trainer(data, torch.zeros(len(data), dtype=torch.long), 1, lr=1e-3)
    constant = data.mean(dim=0, keepdim=True).expand(32, -1, -1)
    condition = torch.ones(32, 1)
    for _ in range(200):
        real = data[torch.randint(len(data), (32,))]
        values = trainer.discriminator_step(real, constant, condition)
    assert values["clean_accuracy"] > 0.95
    assert values["clean_accuracy"] == values["d_accuracy"]  # no instance noise: the same


def test_without_the_adversarial_term_the_discriminator_sends_no_gradient() -> None:
    """alpha_adversarial = 0: the generator's update does not depend on the discriminator at
    all (two discriminators, one step each from the same generator and random state, give the
    same generator); with the term it does."""
    import torch

    data = _two_modes()
    labels = torch.zeros(len(data), dtype=torch.long)

    def generator_after_one_step(alpha: float, discriminator_seed: int) -> list[Any]:
        torch.manual_seed(0)
        trainer = _trainer(data, labels, 1, alpha_adversarial=alpha, lr=1e-2)
        torch.manual_seed(discriminator_seed)
        for parameter in trainer.D.parameters():
            parameter.data.normal_()
        torch.manual_seed(1)
        trainer.step()
        return [p.detach().clone() for p in trainer.G.parameters()]

    for first, second in zip(
        generator_after_one_step(0.0, 1), generator_after_one_step(0.0, 2), strict=True
    ):
        torch.testing.assert_close(first, second, rtol=0, atol=0)
    differs = [
        not torch.equal(a, b)
        for a, b in zip(
            generator_after_one_step(1.0, 1), generator_after_one_step(1.0, 2), strict=True
        )
    ]
    assert any(differs)


def test_gan_paper_composes_to_the_papers_hyper_parameters(cfg) -> None:
    """Section 3.3 and 4.1: the MLP of 512 hidden units, eq. 16 with a1 * adversarial + a2 *
    DILATE (against a random ground-truth trajectory) + a3 * jerk, Adam at 1e-4, batches of 64,
    300 epochs, one latent cell; nothing lfdkit adds (R1, instance noise, template, MSE term)."""
    learner = cfg("learner=gan_paper").learner
    expected = {
        "width": 512, "depth": 1, "latent_dim": 1, "latent": "gaussian", "lr": 1e-4,
        "lr_discriminator": None, "batch_size": 64, "epochs": 300, "alpha_adversarial": 1.0,
        "alpha_dilate": 1.0, "alpha_reconstruction": 0.0, "pairing": "random", "r1": 0.0,
        "instance_noise": 0.0, "template": False, "accuracy_tolerance": 0.1,
    }  # fmt: skip
    assert {key: learner[key] for key in expected} == expected
    assert learner.name == "gan" and learner.alpha_jerk > 0
    built = LEARNERS.build("gan", {k: v for k, v in learner.items() if k != "name"})
    assert built.config.steps_per_epoch == 5  # the one named fix to the schedule


def _fake_steps(monkeypatch: pytest.MonkeyPatch, values: dict[int, float]) -> None:
    """Make step ``k`` (counted from 1) report ``values[k]`` as its generator loss."""
    real_step = training._Trainer.step
    count = {"n": 0}

    def step(self: training._Trainer) -> dict[str, float]:
        count["n"] += 1
        row = real_step(self)
        if count["n"] in values:
            row["loss_g"] = values[count["n"]]
        return row

    monkeypatch.setattr(training._Trainer, "step", step)


def test_divergence_keeps_the_last_good_weights(
    sevens: DemoSet, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    reference = fast_learner(epochs=3).fit(sevens)  # what the weights are after 3 epochs
    _fake_steps(monkeypatch, {7: math.nan})  # 2 steps per epoch: epoch 4 goes bad
    learner = fast_learner(epochs=10).fit(sevens)
    report = learner.report()
    assert report["stopped"] == "diverged" and report["epochs"] == 3
    assert "diverged at epoch 4" in report["message"] and "epoch 3" in report["message"]
    assert "diverged at epoch 4" in caplog.text
    np.testing.assert_array_equal(learner.generate().positions, reference.generate().positions)


def test_an_exploding_loss_counts_as_divergence(
    sevens: DemoSet, monkeypatch: pytest.MonkeyPatch
) -> None:
    _fake_steps(monkeypatch, {5: 1e12, 6: 1e12})
    report = fast_learner(epochs=10).fit(sevens).report()
    assert report["stopped"] == "diverged" and report["epochs"] == 2
    assert "exploded" in report["message"]


def test_divergence_in_the_first_epoch_raises(
    sevens: DemoSet, monkeypatch: pytest.MonkeyPatch
) -> None:
    _fake_steps(monkeypatch, {1: math.inf})
    with pytest.raises(training.TrainingDivergedError, match="first epoch"):
        fast_learner().fit(sevens)


def test_early_stop_once_accuracy_settles_and_dilate_is_flat(sevens: DemoSet) -> None:
    # Any accuracy is within 0.5 of 0.5, and no relative improvement reaches 100%: the run
    # stops as soon as min_epochs and patience allow.
    learner = fast_learner(
        epochs=100, accuracy_tolerance=0.5, min_delta=1.0, patience=4, min_epochs=7
    ).fit(sevens)
    assert learner.report()["stopped"] == "converged"
    assert learner.report()["epochs"] == 7
    patient = fast_learner(epochs=12, accuracy_tolerance=0.5, min_delta=1.0, patience=50)
    report = patient.fit(sevens).report()
    assert report["stopped"] == "max_epochs" and report["epochs"] == 12


def test_fit_refuses_constant_demonstrations() -> None:
    still = DemoSet((Demonstration.from_positions(np.ones((20, 2))),) * 2)
    with pytest.raises(DataError, match="same"):
        fast_learner().fit(still)


def test_pipeline_logs_plots_saves_and_reloads(cfg, tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    result = Pipeline.from_config(cfg("experiment=gan_fast", "metrics=[dtw]"), run_dir).run()
    epochs = result.metrics["learner"]["epochs"]
    with (run_dir / "gan_training.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == epochs and list(rows[0]) == list(training.HISTORY_COLUMNS)
    assert all(0.0 <= float(r["d_accuracy"]) <= 1.0 for r in rows)
    assert (run_dir / "figures" / "gan_losses.png").read_bytes()[:4] == b"\x89PNG"
    assert (run_dir / "learner" / "gan.pt").is_file()

    again_dir = tmp_path / "again"
    reloaded = Pipeline.from_config(
        cfg("experiment=gan_fast", "metrics=[dtw]", f"checkpoint.load={run_dir / 'learner'}"),
        again_dir,
    ).run()
    np.testing.assert_array_equal(
        reloaded.trajectories["generated"], result.trajectories["generated"]
    )
    assert not (again_dir / "gan_training.csv").exists()  # loaded, not trained
    # The run dir itself names its learner (as checkpoint.resume=RUN_DIR does).
    from_run = Pipeline.from_config(
        cfg("experiment=gan_fast", "metrics=[dtw]", f"checkpoint.load={run_dir}"),
        tmp_path / "from_run",
    ).run()
    np.testing.assert_array_equal(
        from_run.trajectories["generated"], result.trajectories["generated"]
    )


def test_importing_the_plugin_does_not_import_torch() -> None:
    import subprocess
    import sys

    code = "import lfdkit.learners.gan, sys; print('torch' in sys.modules, 'numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


# ------------------------------------------------------------------------------------------------
# quality on real data (slow): the default learner against the mean, on held-out clean demos

#: Regression guards on three shapes (the 30-shape comparison is bench_ablation's).
SHAPES = [
    ("handwriting", "7", 1.0),
    ("lasa", "GShape", 3.0),
    ("lasa", "WShape", 3.0),
]


#: How far above the ``mean`` learner's DTW the GAN's ``generate()`` may lie on one single-path
#: shape. ``generate()`` is E_z[G(c, z)] over the learned distribution, not the class mean, so on
#: a single-path shape it sits a little off the mean (measured 0.5-6 % above it on these shapes);
#: the 30-shape comparison, where it is lower on average, is the benchmark's (bench_ablation).
NEAR = 0.10


def reproduction(
    cfg, dataset: str, shape: str, learner: str, sigma: float, *extra: str
) -> dict[str, float]:
    """Table 1's protocol: 2 held-out clean demos, Gaussian noise ``sigma`` on the training
    demos (dataset units), metrics in dataset units."""
    overrides = [
        *extra,
        "experiment=table1",
        f"dataset={dataset}",
        f"dataset.shape={shape}",
        f"learner={learner}",
        f"preprocess.filters.noise.sigma={sigma}",
        "metrics=[dtw,jerk]",
    ]
    if learner == "gan":
        overrides.append("learner.progress=false")
    return Pipeline.from_config(cfg(*overrides)).run().metrics["reproduction"]


@pytest.mark.slow
@pytest.mark.parametrize("dataset,shape,sigma", SHAPES, ids=[s for _, s, _ in SHAPES])
def test_dtw_near_the_mean_and_smoother(cfg, dataset: str, shape: str, sigma: float) -> None:
    gan = reproduction(cfg, dataset, shape, "gan", 0.0)
    mean = reproduction(cfg, dataset, shape, "mean", 0.0)
    print(f"{shape}: DTW gan {gan['dtw']:.4f} mean {mean['dtw']:.4f}")
    assert gan["dtw"] <= (1 + NEAR) * mean["dtw"]
    assert gan["jerk"] < mean["jerk"]


@pytest.mark.slow
@pytest.mark.parametrize("dataset,shape,sigma", SHAPES[:2], ids=[s for _, s, _ in SHAPES[:2]])
def test_noisy_demonstrations_give_a_smooth_trajectory(
    cfg, dataset: str, shape: str, sigma: float
) -> None:
    """Far smoother than the noisy demonstrations' own mean, smoother than the ``mean`` learner on
    the (already denoised) Bézier training set, and near it on the held-out demos."""
    gan = reproduction(cfg, dataset, shape, "gan", sigma)
    mean = reproduction(cfg, dataset, shape, "mean", sigma)
    noisy = reproduction(cfg, dataset, shape, "mean", sigma, "representation=raw")
    print(
        f"{shape} sigma {sigma}: jerk gan {gan['jerk']:.3g} mean {mean['jerk']:.3g} "
        f"noisy mean {noisy['jerk']:.3g}"
    )
    assert gan["jerk"] < 0.05 * noisy["jerk"]
    assert gan["jerk"] < mean["jerk"]
    assert gan["dtw"] <= (1 + NEAR) * mean["dtw"]


def test_the_stopping_rule_needs_settled_accuracy_and_flat_dilate() -> None:
    cfg = GanConfig(accuracy_tolerance=0.1, patience=5, min_delta=1e-3, min_epochs=10)
    improving = [
        {"d_accuracy": 0.9, "clean_accuracy": 0.9, "objective": 10.0 - i} for i in range(10)
    ]
    flat_and_settled = improving + [
        {"d_accuracy": 0.9, "clean_accuracy": 0.5 + 0.05 * (-1) ** i, "objective": 1.0}
        for i in range(5)
    ]
    assert training._settled(flat_and_settled, cfg)
    # The clean accuracy decides, not the one the discriminator trains on (with noise).
    noisy_only = improving + [{"d_accuracy": 0.5, "clean_accuracy": 0.8, "objective": 1.0}] * 5
    assert not training._settled(noisy_only, cfg)
    unsettled = improving + [{"d_accuracy": 0.8, "clean_accuracy": 0.8, "objective": 1.0}] * 5
    assert not training._settled(unsettled, cfg)
    assert not training._settled(flat_and_settled[:8], cfg)  # before min_epochs
    # Checkpoints written before the clean accuracy was logged: their d_accuracy stands in.
    older = [
        {"d_accuracy": r["clean_accuracy"], "objective": r["objective"]} for r in flat_and_settled
    ]
    assert training._settled(older, cfg)


def test_a_discriminator_at_chance_does_not_stop_an_improving_generator() -> None:
    """A discriminator held at chance by construction (every epoch exactly 0.5, e.g. one blinded
    by noise) stops training only once the generator's objective has settled too."""
    cfg = GanConfig(accuracy_tolerance=0.1, patience=20, min_delta=1e-3, min_epochs=50)
    history = []
    for epoch in range(300):
        objective = 1.0 / (1 + epoch) if epoch < 200 else 1.0 / 200
        history.append({"d_accuracy": 0.5, "clean_accuracy": 0.5, "objective": objective})
        if training._settled(history, cfg):
            break
    assert len(history) > 200  # not while the objective kept improving (epochs 50-200)


def test_the_stop_rule_fires_on_a_balanced_problem() -> None:
    """Demonstrations the generator can reproduce exactly (one trajectory, drawn four times):
    with the template, the mixture latent (codes with little noise about them) and cover pairs
    against 8 draws it starts there, the discriminator cannot tell real from generated (accuracy
    0.5), and training stops by the balance rule long before the epoch cap. (The default's
    Gaussian latent and 32 draws leave most samples to the adversary, whose noise the
    discriminator still sees in the last epochs on this toy.)"""
    t = np.linspace(0.0, 1.0, 100)
    curve = np.stack([np.sin(2 * np.pi * t), t], axis=1)
    demos = DemoSet(tuple(Demonstration(curve, t, "toy") for _ in range(4)))
    learner = fast_learner(
        template=True, latent="mixture", latent_draws=8, epochs=300, patience=10, min_epochs=10
    ).fit(demos)
    report = learner.report()
    assert report["stopped"] == "converged" and report["epochs"] < 150
    assert abs(report["final"]["clean_accuracy"] - 0.5) <= 0.1
    made = learner.generate("toy", n_points=100).positions
    np.testing.assert_allclose(made, curve, atol=0.02)


def test_numpy_generation_matches_the_torch_generator(sevens: DemoSet) -> None:
    import torch

    learner = fast_learner(latent_dim=3).fit(sevens)
    z = np.random.default_rng(0).standard_normal((4, 3))
    with torch.no_grad():
        condition = torch.ones(4, 1)
        internal = learner._generator(condition, torch.as_tensor(z, dtype=torch.float32))
    expected = internal.numpy() * learner._meta["scale"] + np.asarray(learner._meta["centre"])
    made = learner._forward(0, z)
    np.testing.assert_allclose(made, expected, atol=1e-4 * np.ptp(expected))
