"""What a finished run dir answers: its one fit time, ``lfdkit show`` and ``lfdkit eval``."""

from __future__ import annotations

from pathlib import Path

import pytest

from lfdkit import Pipeline
from lfdkit.report import flatten


@pytest.fixture(scope="module")
def mean_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished quick run (mean learner, 2D handwriting '7')."""
    from tests.conftest import compose

    run_dir = tmp_path_factory.mktemp("runs") / "quick"
    Pipeline.from_config(compose(["metrics=[dtw,mse]"]), run_dir).run()
    return run_dir


@pytest.mark.parametrize(
    "extra", [(), ("experiment=gan_fast", "learner.epochs=2", "learner.min_epochs=2")]
)
def test_metrics_hold_one_fit_time(cfg, tmp_path: Path, extra: tuple[str, ...]) -> None:
    result = Pipeline.from_config(cfg(*extra, "metrics=[dtw]"), tmp_path / "run").run()
    times = [key for key in flatten(result.metrics) if "time_s" in key or "seconds" in key]
    assert times == ["fit_seconds"]
    assert result.metrics["fit_seconds"] > 0
