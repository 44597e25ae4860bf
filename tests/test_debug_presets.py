"""``debug=`` presets: ``fast`` runs every stage in seconds, ``overfit`` learns one
demonstration until the GAN reproduces it."""

from __future__ import annotations

from pathlib import Path

from lfdkit import Pipeline
from lfdkit.config import compose

#: The height of the built-in handwriting (``dataset.size_mm``), the scale of the overfit check.
HEIGHT_MM = 40.0


def test_fast_runs_every_stage_with_a_few_gan_epochs(tmp_path: Path) -> None:
    cfg = compose(["debug=fast"])
    assert cfg.learner.name == "gan" and cfg.robot.name == "kinematic"
    assert cfg.generaliser.name == "affine" and cfg.report.figures is False
    result = Pipeline.from_config(cfg, tmp_path).run()
    metrics = result.metrics
    assert metrics["learner"]["epochs"] == 3 and metrics["dataset"]["n_dims"] == 3
    assert {"reproduction", "generalisation", "robot"} <= set(metrics)
    assert "figures" not in metrics  # no figure at all: the GAN's loss curves neither
    assert not (tmp_path / "figures").exists()


def test_fast_keeps_the_groups_given_on_the_command_line() -> None:
    cfg = compose(["robot=none", "generaliser=none", "dataset=handwriting", "debug=fast"])
    assert (cfg.robot.name, cfg.generaliser.name, cfg.dataset.name) == (
        "none",
        "none",
        "handwriting",
    )
    assert cfg.learner.epochs == 3


def test_overfit_reproduces_its_one_demonstration_and_a_short_training_does_not(
    tmp_path: Path,
) -> None:
    cfg = compose(["debug=overfit"])
    assert cfg.dataset.n_demos == 1 and cfg.representation.name == "raw"
    trained = Pipeline.from_config(cfg, tmp_path / "overfit").run().metrics
    assert trained["learner"]["epochs"] == cfg.learner.epochs  # no early stop
    assert trained["reproduction"]["rmse"] < 0.02 * HEIGHT_MM
    short = (
        Pipeline.from_config(
            compose(["debug=overfit", "learner.epochs=10", "learner.min_epochs=10"]),
            tmp_path / "short",
        )
        .run()
        .metrics
    )
    assert short["reproduction"]["rmse"] > 0.1 * HEIGHT_MM
