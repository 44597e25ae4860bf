"""Fault: code planted where lfdkit might import it. A config is code, so lfdkit imports only
what the config being run names: a file of the working directory that happens to share a
shipped plugin's name is never run, and a shared run dir's plugins need an explicit opt-in.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from lfdkit import Pipeline, compose
from lfdkit.cli import list_plugins
from lfdkit.config import plugin_entries
from lfdkit.discovery import load_plugins, resolve_plugin_path
from lfdkit.errors import CheckpointError, PluginError

QUICK = ["learner=mean", "generaliser=none", "robot=none", "timing_repeats=1"]
QUICK += ["report.figures=false"]


def plant(folder: Path, name: str) -> Path:
    """A plugin file that, when imported, leaves ``<folder>/RAN`` (the attack's payload)."""
    marker = folder / "RAN"
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"from pathlib import Path\nPath({str(marker)!r}).write_text('ran')\n")
    return marker


def test_a_shipped_preset_never_runs_a_file_of_the_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    marker = plant(tmp_path, "plugins/savgol.py")
    monkeypatch.chdir(tmp_path)
    entries = plugin_entries(compose(["preprocess=smooth"]))
    load_plugins(entries)
    assert not marker.exists()
    from lfdkit.config import project_root

    assert [resolve_plugin_path(e) for e in entries] == [project_root() / "plugins/savgol.py"]
    assert list_plugins(["preprocess=smooth"]) == 0  # and neither does `lfdkit plugins`
    assert not marker.exists()


def test_relative_plugin_paths_mean_the_working_directory_only(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(PluginError, match=r"plugin file 'plugins/savgol.py' not found"):
        load_plugins(["plugins/savgol.py"])  # the project's own is not searched for
    with pytest.raises(PluginError, match=r"must name a .py file in lfdkit's own plugins/"):
        load_plugins(["lfdkit:plugins/../lfdkit/cli.py"])
    marker = plant(tmp_path, "mine.py")
    load_plugins(["mine.py"])  # what the user named is what runs
    assert marker.exists()


def test_a_run_dirs_plugins_load_only_when_trusted(tmp_path: Path) -> None:
    out = tmp_path / "shared_model"
    Pipeline.from_config(compose([*QUICK, "preprocess=smooth"])).run(out)
    assert Pipeline.from_run_dir(out).generate().n_points > 2  # shipped plugins need no opt-in
    marker = plant(tmp_path, "theirs.py")
    config = yaml.safe_load((out / "config.yaml").read_text())
    config["plugins"] = [str(tmp_path / "theirs.py")]
    (out / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    with pytest.raises(CheckpointError, match=r"lists the plugins \['/.*theirs.py'\]; importing"):
        Pipeline.from_run_dir(out)
    assert not marker.exists()
    Pipeline.from_run_dir(out, trust_plugins=True)
    assert marker.exists()


def test_eval_imports_a_run_dirs_plugins_only_with_trust_plugins_true(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``lfdkit eval RUN_DIR``: a run whose config lists a foreign plugin is refused with the
    command's own opt-in named, and scored once ``trust_plugins=true`` is given."""
    from lfdkit.cli import main

    out = tmp_path / "shared_model"
    Pipeline.from_config(compose(QUICK)).run(out)
    marker = plant(tmp_path, "theirs.py")
    config = yaml.safe_load((out / "config.yaml").read_text())
    config["plugins"] = [str(tmp_path / "theirs.py")]
    (out / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    assert main(["eval", str(out)]) == 2
    err = capsys.readouterr().err
    assert "add trust_plugins=true (lfdkit eval" in err and not marker.exists()
    assert main(["eval", str(out), "trust_plugins=maybe"]) == 2
    assert "trust_plugins = 'maybe' should be true or false" in capsys.readouterr().err
    assert main(["eval", str(out), "trust_plugins=true", "metrics=[dtw]"]) == 0
    assert marker.exists() and "dtw" in capsys.readouterr().out
