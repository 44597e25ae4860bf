"""Several modes and sample sets: coverage, precision and the other sample scores, the GAN's
cover pairing and mixture latent, the ``sample`` API of the learners, and the handwriting class
drawn in two styles."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lfdkit.datasets.handwriting import HandwritingDataset
from lfdkit.errors import ConfigError, DataError
from lfdkit.learners.gan import GanLearner
from lfdkit.metrics.modes import (
    bandwidth,
    coverage,
    distances,
    generalisation,
    mmd,
    precision,
    rms_spread,
    spread,
    spread_ratio,
)
from lfdkit.registry import LEARNERS
from lfdkit.types import Demonstration, DemoSet

TIMES = np.linspace(0.0, 1.0, 50)


def line(height: float) -> np.ndarray:
    """A horizontal line at ``height``, 50 samples over x in [0, 1]."""
    return np.column_stack([TIMES, np.full_like(TIMES, height)])


def test_spread_is_the_largest_nearest_neighbour_distance() -> None:
    demos = [line(0.0), line(1.0), line(10.0), line(12.0)]
    assert spread(demos) == pytest.approx(2.0)  # 0-1: 1, 10-12: 2; the paths are 9 apart
    assert distances([line(0.0)], [line(3.0)])[0, 0] == pytest.approx(3.0)
    with pytest.raises(DataError, match="at least 2"):
        spread([line(0.0)])


def test_coverage_and_precision_on_hand_made_samples() -> None:
    demos = [line(0.0), line(1.0), line(10.0), line(11.0)]
    radius = spread(demos)  # 1
    one_path = [line(0.4), line(0.6)]
    assert coverage(one_path, demos, radius) == 0.5  # the demos at 0 and 1 only
    assert precision(one_path, demos, radius) == 1.0
    between = [line(5.5)]  # the paths' mean: nobody drew it
    assert coverage(between, demos, radius) == 0.0 and precision(between, demos, radius) == 0.0
    both = [line(0.5), line(10.5), line(5.0)]
    assert coverage(both, demos, radius) == 1.0
    assert precision(both, demos, radius) == pytest.approx(2 / 3)
    # DTW ignores timing: a line traced at another pace is the same path.
    slow = np.column_stack([TIMES**2, np.zeros_like(TIMES)])
    assert coverage([slow], [line(0.0)], 0.5, kind="dtw") == 1.0
    assert coverage([slow], [line(0.0)], 0.1, kind="pointwise") == 0.0
    with pytest.raises(DataError, match="at least one sample"):
        coverage([], demos, radius)


def two_arcs(n_demos: int = 8) -> DemoSet:
    """One class along two well separated paths: arcs bulging up (even demos) and down."""
    rng = np.random.default_rng(0)
    demos = []
    for k in range(n_demos):
        sign = 1.0 if k % 2 == 0 else -1.0
        height = sign * (1.0 + 0.15 * rng.standard_normal())
        y = height * np.sin(np.pi * TIMES) + 0.05 * rng.standard_normal()
        demos.append(Demonstration(np.column_stack([TIMES, y]), TIMES, "arc", "m"))
    return DemoSet(tuple(demos), "m")


SMALL_GAN = {
    "n_points": 16,
    "width": 128,
    "epochs": 60,
    "min_epochs": 60,
    "steps_per_epoch": 5,
    "batch_size": 32,
    "progress": False,
    "latent_dim": 4,
    "lr": 1e-3,
}


def small_gan(**overrides: Any):
    return LEARNERS.build("gan", {**SMALL_GAN, **overrides})


@pytest.fixture(scope="module")
def modes_gan():
    """The GAN of experiment=gan_modes (cover pairing, mixture latent), small and short."""
    return small_gan(latent="mixture", latent_draws=8).fit(two_arcs())


def test_gan_samples_cover_two_modes_and_none_lies_between(modes_gan) -> None:
    learner = modes_gan
    positions = [d.positions for d in two_arcs()]
    radius = spread(positions)
    samples = list(learner.sample("arc", 40, 50, seed=0))
    assert coverage(samples, positions, radius) == 1.0  # every demo, on both paths
    assert precision(samples, positions, radius) >= 0.8
    # None between the paths (1.27 apart): every sample within a quarter of that of a demo.
    assert distances(samples, positions).min(axis=1).max() < 0.3
    mid = np.array(samples)[:, 25, 1]
    assert (mid > 0.5).sum() >= 10 and (mid < -0.5).sum() >= 10
    np.testing.assert_array_equal(np.array(samples), learner.sample("arc", 40, 50, seed=0))
    # generate() is the generator's mean: the two paths' average, near the middle line; the
    # mode estimate is one of the paths.
    assert np.abs(learner.generate("arc", 50).positions[:, 1]).max() < 0.6
    assert np.abs(learner.estimate("arc", "mode", 50)[25, 1]) > 0.7


def test_a_saved_modes_gan_samples_the_same(modes_gan, tmp_path: Path) -> None:
    modes_gan.save(tmp_path / "learner")
    loaded = GanLearner.load(tmp_path / "learner")
    assert loaded.params["pairing"] == "cover" and loaded.params["latent"] == "mixture"
    np.testing.assert_allclose(
        loaded.sample("arc", 5, 50, seed=3), modes_gan.sample("arc", 5, 50, seed=3), atol=1e-9
    )
    np.testing.assert_allclose(
        loaded.generate("arc", 50).positions, modes_gan.generate("arc", 50).positions, atol=1e-9
    )
    # A checkpoint written before these parameters existed loads with the values it was
    # trained with, and one that holds a parameter since removed loads too.
    meta = json.loads((tmp_path / "learner" / "learner.json").read_text())
    for key in ("pairing", "latent_draws", "latent", "temperature", "r1", "estimate"):
        del meta["params"][key]
    meta["params"]["mean_dilate"] = 0.1
    (tmp_path / "learner" / "learner.json").write_text(json.dumps(meta))
    older = GanLearner.load(tmp_path / "learner")
    assert older.params["pairing"] == "random" and older.params["latent"] == "gaussian"
    assert older.params["temperature"] == 1.0 and older.params["r1"] == 0.0
    assert "mean_dilate" not in older.params
    # It generated the generator at latent vector 0, and still does.
    np.testing.assert_allclose(
        older.generate("arc", 50).positions, older.estimate("arc", "zero", 50), atol=1e-12
    )


def test_nearest_pairing_and_a_gaussian_latent_are_options() -> None:
    """IMLE both ways (nearest) holds the samples onto the demonstrations; a Gaussian latent's
    (the default) connected mass leaves some samples between two paths, which the mixture does
    not."""
    demos = two_arcs()
    positions = [d.positions for d in demos]
    radius = spread(positions)
    nearest = (
        small_gan(pairing="nearest", latent="mixture", latent_draws=8)
        .fit(demos)
        .sample("arc", 40, 50, seed=0)
    )
    assert coverage(list(nearest), positions, radius) == 1.0
    assert precision(list(nearest), positions, radius) >= 0.9
    gaussian = small_gan(latent="gaussian").fit(demos).sample("arc", 40, 50, seed=0)
    assert coverage(list(gaussian), positions, radius) == 1.0
    assert precision(list(gaussian), positions, radius) < 0.9


def test_random_pairing_puts_the_samples_between_the_modes() -> None:
    """What cover pairing fixes: compared with random demos (the paper), every sample goes to
    the mean."""
    demos = two_arcs()
    positions = [d.positions for d in demos]
    random = small_gan(pairing="random", latent="gaussian")
    samples = list(random.fit(demos).sample("arc", 40, 50, seed=0))
    assert precision(samples, positions, spread(positions)) == 0.0


def test_nearest_pairing_needs_latent_noise() -> None:
    with pytest.raises(ConfigError, match="learner 'gan': pairing"):
        LEARNERS.build("gan", {"pairing": "nearest", "latent_dim": 0})
    with pytest.raises(ConfigError, match="learner 'gan'.*latent"):
        LEARNERS.build("gan", {"latent": "uniform"})


def test_promp_samples_its_weight_distribution_and_mean_repeats() -> None:
    demos = two_arcs()
    promp = LEARNERS.build("promp", {}).fit(demos)
    samples = promp.sample("arc", 200, 50, seed=1)
    assert samples.shape == (200, 50, 2) and np.std(samples[:, 25, 1]) > 0.5
    np.testing.assert_array_equal(samples, promp.sample("arc", 200, 50, seed=1))
    expected = promp.generate("arc", 50).positions
    assert np.abs(samples.mean(axis=0) - expected).max() < 0.2
    mean = LEARNERS.build("mean", {}).fit(demos)
    repeated = mean.sample("arc", 3, 50)
    assert repeated.shape == (3, 50, 2)
    np.testing.assert_array_equal(repeated[2], mean.generate("arc", 50).positions)
    with pytest.raises(DataError, match="n >= 1"):
        mean.sample("arc", 0)


def test_handwriting_a_in_two_styles_alternates_its_paths() -> None:
    demos = HandwritingDataset(shape="A_two_styles", n_demos=4, n_points=300).load()
    assert demos.labels == ["A_two_styles"] and len(demos) == 4
    starts = np.array([d.positions[0, 0] for d in demos])
    assert starts[1] - starts[0] > 30 and starts[3] - starts[2] > 30  # from either foot (40 mm)
    same, other = distances([demos[0].positions], [demos[2].positions, demos[1].positions])[0]
    assert other > 2 * same


def test_stratified_latent_codes_take_every_code_once_per_run() -> None:
    """Under nearest pairing each real trajectory is compared with one sample per code, so the
    code it is matched with is the nearest of all of them (not of a random few)."""
    import torch

    from lfdkit.learners.gan.networks import MIXTURE_NOISE, latent_codes

    torch.manual_seed(0)
    z = latent_codes(6 * 9, 8, "mixture", torch.device("cpu"), every=9).view(6, 9, 8)
    codes = z.argmax(dim=-1)
    for run in codes:
        assert sorted(run[:8].tolist()) == list(range(8))  # the 8 draws: every code once
        assert run[8] == run[0]  # the ninth wraps round
    assert float((z - torch.nn.functional.one_hot(codes, 8)).std()) == pytest.approx(
        MIXTURE_NOISE, rel=0.2
    )
    free = latent_codes(4000, 8, "mixture", torch.device("cpu")).argmax(dim=-1)
    assert np.bincount(free.numpy(), minlength=8).min() > 400  # uniform without `every`


def test_temperature_scales_the_sampling_noise_about_each_code(modes_gan) -> None:
    """The truncation trick: ``temperature`` scales the latent noise of ``sample()`` (not of
    training); 0 leaves the bare codes, one trajectory per code, and lower temperatures keep
    the samples closer to their code's trajectory."""
    from lfdkit.learners.gan.networks import MIXTURE_NOISE, sample_latent

    rng = np.random.default_rng(0)
    for temperature in (0.0, 0.5, 1.0):
        z = sample_latent(np.random.default_rng(1), 4000, 8, "mixture", temperature)
        noise = z - np.eye(8)[z.argmax(axis=1)]
        assert noise.std() == pytest.approx(temperature * MIXTURE_NOISE, abs=2e-3)
    gaussian = sample_latent(rng, 4000, 8, "gaussian", 0.5)
    assert gaussian.std() == pytest.approx(0.5, rel=0.05)

    assert modes_gan.params["temperature"] == 1.0  # the default: the training distribution
    bare = modes_gan.sample("arc", 40, 50, seed=0, temperature=0.0)
    assert len(np.unique(bare.round(9), axis=0)) <= modes_gan.params["latent_dim"]
    codes = modes_gan.sample("arc", 40, 50, seed=7, temperature=0.0)
    spreads = {}
    for temperature in (0.25, 1.0):
        drawn = modes_gan.sample("arc", 40, 50, seed=7, temperature=temperature)
        # the same seed draws the same codes: each sample's distance from its bare code
        spreads[temperature] = float(np.abs(drawn - codes).mean())
    assert 0 < spreads[0.25] < 0.5 * spreads[1.0]
    np.testing.assert_array_equal(
        modes_gan.sample("arc", 5, 50, seed=3),
        modes_gan.sample("arc", 5, 50, seed=3, temperature=1.0),
    )
    for bad in (-1.0, float("nan"), "0.5", True):
        with pytest.raises(DataError, match="temperature"):
            modes_gan.sample("arc", 5, 50, temperature=bad)


def test_sample_scores_on_hand_made_sets() -> None:
    """mmd, spread and generalisation on lines whose distances are known."""
    demos = [line(h) for h in (0.0, 1.0, 2.0, 3.0)]
    width = bandwidth(demos)  # the median of the pairwise distances 1, 1, 1, 2, 2, 3
    assert width == pytest.approx(1.5)
    assert mmd(demos, demos, width) == pytest.approx(0.0, abs=1e-7)
    far = [line(h + 20.0) for h in (0.0, 1.0)]
    assert mmd(far, demos, width) == pytest.approx(
        np.sqrt(np.mean(np.exp(-0.5 * (np.subtract.outer([20, 21], [20, 21]) / 1.5) ** 2))
                + np.mean(np.exp(-0.5 * (np.subtract.outer([0, 1, 2, 3], [0, 1, 2, 3]) / 1.5) ** 2))),
        rel=1e-6,
    )  # fmt: skip
    assert mmd([line(1.5)], demos, width) < mmd([line(5.0)], demos, width)
    assert rms_spread([line(0.0), line(2.0)]) == pytest.approx(1.0)
    assert spread_ratio([line(7.0)] * 3, demos) == pytest.approx(0.0, abs=1e-12)  # no spread
    assert spread_ratio(demos, demos) == pytest.approx(1.0)
    # Held out at 1.5 and 4: the training lines 0, 1, 3; a sample at 1.5 halves the first
    # ratio, replaying the training set scores 1.
    training, held = [line(0.0), line(1.0), line(3.0)], [line(1.5), line(4.0)]
    np.testing.assert_allclose(generalisation(training, held, training), [1.0, 1.0])
    np.testing.assert_allclose(generalisation([line(1.5), line(3.5)], held, training), [0.0, 0.5])
    with pytest.raises(DataError, match="same"):
        bandwidth([line(1.0), line(1.0)])
    with pytest.raises(DataError, match="equals a training one"):
        generalisation(training, [line(1.0)], training)


def test_a_sampling_learners_samples_are_kept_and_drawn(cfg, tmp_path: Path, monkeypatch) -> None:
    """The run keeps a few of ``sample()``'s draws for a learner that samples, and learned.png
    draws them beside ``generate()``'s trajectory; the mean learner has none."""
    from lfdkit import plotting
    from lfdkit.pipeline import Pipeline

    result = Pipeline.from_config(cfg("experiment=gan_fast"), tmp_path / "gan").run()
    samples, generated = result.trajectories["samples"], result.trajectories["generated"]
    assert samples.shape == (8, *generated.shape)
    assert np.ptp(samples, axis=0).max() > 0  # distinct draws, not one trajectory repeated
    plt = plotting.pyplot()
    kept: list[Any] = []
    monkeypatch.setattr(plt, "close", kept.append)
    plotting.plot_learned(result, tmp_path / "learned.png")
    labels = kept[0].axes[0].get_legend_handles_labels()[1]
    assert "samples" in labels and "learned" in labels
    mean = Pipeline.from_config(cfg(), tmp_path / "mean").run()
    assert "samples" not in mean.trajectories
