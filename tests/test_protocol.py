"""The studies' protocol: tuning never sees a benchmark's test demonstrations, and table1 gives
every learner both inputs (the raw resampled demonstrations and the Bezier reconstruction)."""

from __future__ import annotations

import importlib.util
import re

import numpy as np
import pytest
import yaml
from conftest import ROOT, compose

from lfdkit.datasets.lasa import LasaDataset
from lfdkit.pipeline import Pipeline, split_demos

#: The studies that report test scores on held-out LASA demonstrations.
BENCHMARKS = ("table1", "lasa_benchmark")
#: table1's protocol: every method on its own input, the rows its summary shows first.
PROTOCOL = ("gan bezier", "gan_paper bezier", "mean bezier", "dmp raw", "promp raw", "gmr raw")


def demo_indices(demos) -> dict[str, set[int]]:
    """``{shape: indices}`` of LASA demonstrations, read from their sources (``lasa:Sshape#5``)."""
    found: dict[str, set[int]] = {}
    for demo in demos:
        shape, index = re.fullmatch(r"lasa:(\w+)#(\d+)", demo.source).groups()
        found.setdefault(shape, set()).add(int(index))
    return found


def split_of(experiment: str, shape: str) -> tuple[dict[str, set[int]], dict[str, set[int]]]:
    """``(training, evaluation)`` demonstration indices of ``experiment`` on ``shape``, as its
    pipeline loads and splits them."""
    pipeline = Pipeline.from_config(
        compose([f"experiment={experiment}", f"dataset.shape={shape}"])
    ).validate()
    train, test = split_demos(pipeline.raw, pipeline.stages.n_test)
    assert test is not None, f"{experiment} scores on its training demonstrations"
    return demo_indices(train), demo_indices(test)


def bench_lasa():
    """``benchmarks/bench_lasa.py`` as a module."""
    spec = importlib.util.spec_from_file_location("bench_lasa", ROOT / "benchmarks/bench_lasa.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench


def bench_lasa_test_indices(shape: str) -> set[int]:
    """The held-out demonstrations of ``benchmarks/bench_lasa.py`` (those after ``N_TRAIN``)."""
    return set(range(bench_lasa().N_TRAIN, len(LasaDataset(shape=shape).load())))


@pytest.mark.parametrize("shape", ["Sshape", "GShape"])
def test_tuning_never_loads_a_benchmark_test_demonstration(shape: str) -> None:
    tune_train, validation = split_of("tune_gan", shape)
    assert validation[shape] and tune_train[shape]
    assert not validation[shape] & tune_train[shape]
    seen_by_tuning = tune_train[shape] | validation[shape]
    tests = {name: split_of(name, shape)[1][shape] for name in BENCHMARKS}
    tests["bench_lasa.py"] = bench_lasa_test_indices(shape)
    for name, test in tests.items():
        assert test, name
        assert not seen_by_tuning & test, f"tune_gan uses {name}'s test demos {test}"


def test_table1_sweeps_every_learner_over_both_representations() -> None:
    node = yaml.safe_load((ROOT / "conf" / "experiment" / "table1.yaml").read_text())
    params = node["hydra"]["sweeper"]["params"]
    learners = params["learner"].split(",")
    assert set(params["representation"].split(",")) == {"raw", "bezier"}
    summary = compose(["experiment=table1"]).summary
    assert list(summary.rows) == ["choices.learner", "representation.name"]
    expected = {f"{learner} {rep}" for learner in learners for rep in ("raw", "bezier")}
    assert set(summary.order) == expected  # a row for every learner on every input
    assert tuple(summary.order[: len(PROTOCOL)]) == PROTOCOL


@pytest.mark.parametrize("representation,n_training", [("raw", 5), ("bezier", 50)])
def test_table1_job_trains_on_the_representation_it_names(
    representation: str, n_training: int
) -> None:
    config = compose(["experiment=table1", "learner=mean", f"representation={representation}"])
    pipeline = Pipeline.from_config(config).fit()
    training = pipeline.representation.training_set(np.random.default_rng(0))
    assert len(training) == n_training  # raw: the 5 demos; bezier: each with 9 augmented copies


def test_bench_lasa_validation_split_is_tune_gans() -> None:
    """``bench_lasa.py --validation`` (how the GAN's defaults were chosen) trains and scores on
    tune_gan's demonstrations and never loads the benchmark's test demonstrations."""
    bench = bench_lasa()
    shape = "Sshape"
    tune_train, validation = split_of("tune_gan", shape)
    train, clean_mean, held_out = bench.split(shape, 0.0, validation=True)
    assert demo_indices(train)[shape] == tune_train[shape] == {0, 1, 2}
    demos = [d.positions for d in LasaDataset(shape=shape).load()]
    assert len(held_out) == len(validation[shape]) == 2
    for index, reference in zip(sorted(validation[shape]), held_out, strict=True):
        np.testing.assert_allclose(reference[[0, -1]], demos[index][[0, -1]])
    test_train, _, test_held = bench.split(shape, 0.0)
    assert demo_indices(test_train)[shape] == set(range(bench.N_TRAIN))
    assert len(test_held) == 2
