"""Round 4 of black-box attacks (2026-12-21): the run-dir commands, reruns into one dir, the
Python API's refusals. Each case once gave a traceback, stale files or silently wrong data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from lfdkit.errors import ConfigError, OutputError
from lfdkit.pipeline import Pipeline


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from conftest import compose

    out = tmp_path_factory.mktemp("round4") / "run"
    Pipeline.from_config(compose(["report.figures=true"]), out).run()
    return out


def test_eval_reads_a_folder_of_files_and_never_writes_over_a_file(
    quick_run: Path, tmp_path: Path
) -> None:
    from lfdkit.run_commands import eval_main, evaluate

    folder = tmp_path / "demos"
    folder.mkdir()
    t = np.linspace(0.0, 1.0, 80)
    for i in range(2):
        np.save(folder / f"seven_{i}.npy", np.c_[20 * t, 30 * np.sin(2 * t + 0.1 * i)])
    result = evaluate(quick_run, ["dataset=files", f"dataset.path={folder}"])
    assert result["n_references"] == 2 and np.isfinite(result["scores"]["dtw"])
    before = (quick_run / "metrics.json").read_bytes()
    with pytest.raises(OutputError, match="give the path of a new file"):
        eval_main([str(quick_run), f"out={quick_run / 'metrics.json'}"])
    assert (quick_run / "metrics.json").read_bytes() == before
    done = run_cli(["eval", str(quick_run), "dataset=handwriting_3d"], tmp_path, base=())
    assert done.returncode == 2
    assert "the data scored against is 3-D but the run learnt 2-D" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_rerun_into_the_same_dir_leaves_nothing_of_the_first(cfg, tmp_path: Path) -> None:
    """A fixed ``hydra.run.dir``: the second run (no robot, no figures) must not keep the
    first run's figures, export or robot paths beside its own metrics."""
    from lfdkit.export import export

    out = tmp_path / "run"
    Pipeline.from_config(cfg("robot=kinematic", "report.figures=true"), out).run()
    export(out)
    assert (out / "figures" / "robot.png").is_file()
    Pipeline.from_config(cfg("dataset.shape=A"), out).run()
    assert not list((out / "figures").iterdir()) and not list((out / "export").iterdir())
    assert "executed" not in np.load(out / "trajectories.npz")


def test_the_python_api_refuses_what_it_cannot_do(cfg, quick_run: Path) -> None:
    rebuilt = Pipeline.from_run_dir(quick_run)
    with pytest.raises(ConfigError, match="generaliser=none adapts nothing"):
        rebuilt.generalise(start=[0.0, 0.0], goal=[10.0, 10.0])
    with pytest.raises(ConfigError, match="holds no demonstrations to score against"):
        rebuilt.run()


def test_plugins_given_as_one_path_and_print_config_as_a_word(tmp_path: Path) -> None:
    plugin = tmp_path / "median.py"
    plugin.write_text(
        "from lfdkit.learners.mean import MeanLearner\n"
        "from lfdkit.registry import LEARNERS\n\n\n"
        "@LEARNERS.register('round4_median')\n"
        "class Median(MeanLearner):\n    pass\n"
    )
    done = run_cli([f"plugins={plugin}", "learner=round4_median"], tmp_path)
    assert done.returncode == 0, done.stderr[-1500:]
    done = run_cli(["print_config=off"], tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip().endswith("print_config = 'off' should be true or false")


def test_cfg_job_checks_its_overrides_and_show_prints_why_a_run_stopped(tmp_path: Path) -> None:
    done = run_cli(["--cfg", "job", "experiment=quick", "learner=nope"], tmp_path, base=())
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1
    assert "Could not find 'learner/nope'" in done.stderr
    failed = run_cli(["dataset=lasa", "dataset.shape=Nope", "hydra.run.dir=failed"], tmp_path)
    assert failed.returncode == 2
    shown = run_cli(["show", "failed"], tmp_path, base=())
    assert shown.returncode == 0
    error = next(line for line in shown.stdout.splitlines() if line.startswith("error"))
    assert "Nope" in error


def test_loading_a_plugin_learners_checkpoint_names_its_plugin(cfg, tmp_path: Path) -> None:
    from lfdkit.errors import CheckpointError

    plugin = tmp_path / "short.py"
    plugin.write_text(
        "from lfdkit.learners.mean import MeanLearner\n"
        "from lfdkit.registry import LEARNERS\n\n\n"
        "@LEARNERS.register('round4_short')\n"
        "class Short(MeanLearner):\n    pass\n"
    )
    run = tmp_path / "run"
    Pipeline.from_config(cfg(f"plugins=[{plugin}]", "learner=round4_short"), run).run()
    with pytest.raises(CheckpointError, match=rf"learner=round4_short .*'plugins=\[{plugin}\]'"):
        Pipeline.from_config(cfg(f"checkpoint.load={run}")).fit()


@pytest.mark.slow
def test_eval_finds_a_runs_relative_dataset_path_from_another_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``dataset.path=demos`` (relative): ``lfdkit eval RUN_DIR`` run elsewhere scores the
    run's own data, read from the folder the run was started in."""
    from lfdkit.run_commands import evaluate

    (tmp_path / "demos").mkdir()
    t = np.linspace(0.0, 1.0, 80)
    for i in range(3):
        np.save(tmp_path / "demos" / f"arc_{i}.npy", np.c_[20 * t, 30 * np.sin(2 * t + 0.1 * i)])
    done = run_cli(["dataset=files", "dataset.path=demos", "hydra.run.dir=run"], tmp_path)
    assert done.returncode == 0, done.stderr
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    result = evaluate(tmp_path / "run", [])
    assert result["dataset"]["path"] == str(tmp_path / "demos")
    assert result["n_references"] == 3 and np.isfinite(result["scores"]["dtw"])
