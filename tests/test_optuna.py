"""The Optuna sweep of experiment=tune_gan on a small problem (4 trials of a short GAN run)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, run_cli

pytestmark = pytest.mark.slow


def search_space() -> dict[str, tuple[float, float]]:
    """``{key: (low, high)}`` of every interval in tune_gan's ``hydra.sweeper.params``."""
    node = yaml.safe_load((ROOT / "conf" / "experiment" / "tune_gan.yaml").read_text())
    space = {}
    for key, spec in node["hydra"]["sweeper"]["params"].items():
        low, high = re.search(r"interval\(([^,]+),([^)]+)\)", spec).groups()
        space[key] = (float(low), float(high))
    return space


def test_four_trials_improve_on_the_first_and_write_the_best(tmp_path: Path) -> None:
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    optuna = pytest.importorskip("optuna")
    sweep_dir = tmp_path / "sweep"
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    done = run_cli(
        [
            "-m",
            "experiment=tune_gan",
            "hydra.sweeper.n_trials=4",
            f"hydra.sweeper.storage={storage}",
            f"hydra.sweep.dir={sweep_dir}",
            "hydra/callbacks=lfdkit",
            "learner.epochs=10",
            "learner.min_epochs=1",
            "learner.n_points=50",
        ],
        tmp_path,
    )
    assert done.returncode == 0, done.stderr
    objectives, params = [], []
    space = search_space()
    for job in [sweep_dir / str(i) for i in range(4)]:
        metrics = json.loads((job / "metrics.json").read_text())
        assert metrics["n_demos"] == {"train": 3, "test": 2}  # scored on the validation split
        objectives.append(metrics["reproduction"]["dtw"])
        overrides = dict(
            o.split("=", 1) for o in yaml.safe_load((job / ".hydra/overrides.yaml").read_text())
        )
        trial = {key: float(overrides[key]) for key in space}
        assert all(space[k][0] <= v <= space[k][1] for k, v in trial.items()), trial
        params.append(trial)
    assert len({p["learner.lr"] for p in params}) == 4  # four different trials
    best = min(range(4), key=objectives.__getitem__)
    assert objectives[best] < objectives[0]
    results = yaml.safe_load((sweep_dir / "optimization_results.yaml").read_text())
    assert results["best_value"] == pytest.approx(objectives[best], rel=1e-12)
    for key, value in params[best].items():
        assert math.isclose(results["best_params"][key], value, rel_tol=1e-12)
    study = optuna.load_study(study_name="tune_gan", storage=storage)
    values = [t.value for t in sorted(study.trials, key=lambda t: t.number)]
    assert values == pytest.approx(objectives, rel=1e-12)
