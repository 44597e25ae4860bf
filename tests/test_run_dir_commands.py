"""What a finished run dir answers: its one fit time, ``lfdkit show`` and ``lfdkit eval``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from lfdkit import Pipeline
from lfdkit.report import flatten


@pytest.fixture(scope="module")
def mean_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished quick run (mean learner, 2D handwriting '7')."""
    from conftest import compose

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


def _copy(run_dir: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(run_dir, tmp_path / "copy"))


def test_show_names_choices_metrics_files_and_figures(mean_run: Path, capsys) -> None:
    from lfdkit.cli import main

    assert main(["show", str(mean_run)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"run       {mean_run} (complete)"
    assert "learner=mean" in lines[1] and "dataset=handwriting" in lines[1]
    saved = json.loads((mean_run / "metrics.json").read_text())
    assert any(
        line.startswith("metrics   reproduction")
        and f"dtw={saved['reproduction']['dtw']:.4g}" in line
        for line in lines
    )
    files = next(line for line in lines if line.startswith("files"))
    assert "metrics.json" in files and "learner/" in files
    assert lines[-1] == "figures   none"


def test_show_says_a_run_did_not_finish(mean_run: Path, tmp_path: Path, capsys) -> None:
    from lfdkit.cli import main

    copy = _copy(mean_run, tmp_path)
    (copy / "metrics.json").unlink()
    assert main(["show", str(copy)]) == 0
    assert "(unfinished: has no metrics.json)" in capsys.readouterr().out.splitlines()[0]


def test_eval_on_the_runs_own_data_gives_its_scores(mean_run: Path, tmp_path: Path, capsys) -> None:
    from lfdkit.cli import main

    out = tmp_path / "eval.json"
    assert main(["eval", str(mean_run), f"out={out}"]) == 0
    saved = json.loads((mean_run / "metrics.json").read_text())["reproduction"]
    scores = json.loads(out.read_text())["scores"]
    assert scores == pytest.approx(saved, rel=1e-9)
    assert "dtw" in capsys.readouterr().out


def test_eval_scores_other_data_and_another_split(mean_run: Path) -> None:
    from lfdkit.run_commands import evaluate

    own = evaluate(mean_run, [])
    other = evaluate(mean_run, ["dataset.shape=A", "metrics=[dtw]"])
    assert other["dataset"]["shape"] == "A" and list(other["scores"]) == ["dtw"]
    assert other["scores"]["dtw"] > 2 * own["scores"]["dtw"]  # a '7' is far from an 'A'
    held_out = evaluate(mean_run, ["split.n_test=2"])
    assert own["n_references"] == 7 and held_out["n_references"] == 2
    lasa = evaluate(mean_run, ["dataset=lasa", "dataset.shape=Sshape"])
    assert lasa["dataset"]["name"] == "lasa" and lasa["n_references"] == 7


@pytest.mark.parametrize(
    "args,expected",
    [
        (["eval", "{missing}"], "no such run dir"),
        (["eval", "{tmp}"], "is not an lfdkit run dir"),
        (["eval", "{unfinished}"], "has no metrics.json: not a finished run"),
        (["eval", "{no_learner}"], "lacks learner: the run dir is incomplete"),
        (["eval", "{run}", "learner.lr=3"], "changes only dataset, split, label, metrics"),
        (["eval", "{run}", "dataset.shape=A", "junk"], "usage: lfdkit eval RUN_DIR"),
        (["show"], "usage: lfdkit show RUN_DIR"),
    ],
)
def test_a_bad_run_dir_or_override_is_one_line(
    mean_run: Path, tmp_path: Path, capsys, args: list[str], expected: str
) -> None:
    from lfdkit.cli import main

    unfinished = _copy(mean_run, tmp_path / "u")
    (unfinished / "metrics.json").unlink()
    no_learner = _copy(mean_run, tmp_path / "n")
    shutil.rmtree(no_learner / "learner")
    names = {
        "missing": tmp_path / "nope",
        "tmp": tmp_path / "u",
        "unfinished": unfinished,
        "no_learner": no_learner,
        "run": mean_run,
    }
    assert main([arg.format(**names) for arg in args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err
