"""Plugins from a file, a config search path and an installed entry point; import costs."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from lfdkit import Pipeline
from lfdkit.config import project_root
from lfdkit.discovery import load_plugins
from lfdkit.errors import PluginError
from lfdkit.registry import FILTERS, LEARNERS

PLUGIN = textwrap.dedent(
    '''
    import numpy as np
    from lfdkit.filters.base import Filter
    from lfdkit.learners.mean import MeanLearner
    from lfdkit.registry import FILTERS, LEARNERS

    @FILTERS.register("{prefix}_flip")
    class Flip(Filter):
        def __init__(self, axis: int = 0):
            self.axis = axis
        def transform(self, demos):
            return demos.replace([d.with_positions(self.forward(d.positions)) for d in demos])
        def forward(self, positions):
            out = positions.copy()
            out[:, self.axis] *= -1
            return out
        inverse = forward

    @LEARNERS.register("{prefix}_first")
    class First(MeanLearner):
        """Learns the first demonstration only."""
        def fit(self, demos):
            return super().fit(demos.replace([demos[0]]))
    '''
)


def test_plugin_file_and_search_path_config(cfg, tmp_path: Path) -> None:
    plugin = tmp_path / "my_plugin.py"
    plugin.write_text(PLUGIN.format(prefix="tmp"))
    conf = tmp_path / "conf" / "learner"
    conf.mkdir(parents=True)
    (conf / "tmp_first.yaml").write_text(f"name: tmp_first\nplugins: ['{plugin}']\n")
    config = cfg(
        f"hydra.searchpath=[file://{tmp_path / 'conf'}]",
        "learner=tmp_first",
        f"plugins=['{plugin}']",
        "+preprocess.filters.tmp_flip.axis=1",
    )
    result = Pipeline.from_config(config).run()
    assert "tmp_flip" in FILTERS and "tmp_first" in LEARNERS
    # Flipped and flipped back: the report is in dataset units again.
    assert result.trajectories["generated"][:, 1].mean() > 10
    # idempotent: a second load imports nothing again (a re-import would re-register and raise)
    before = (FILTERS.names(), LEARNERS.names())
    load_plugins([str(plugin)])
    assert (FILTERS.names(), LEARNERS.names()) == before


SHORT_MEAN = textwrap.dedent(
    """
    from dataclasses import dataclass

    from lfdkit.learners.mean import MeanConfig, MeanLearner
    from lfdkit.registry import LEARNERS
    from lfdkit.schema import param

    @dataclass(frozen=True)
    class ShortConfig(MeanConfig):
        n_points: int | None = param(50, "samples of the learnt mean", ge=2)

    @LEARNERS.register("{name}", ShortConfig)
    class Short(MeanLearner):
        config: ShortConfig
    """
)


def test_a_registered_learner_is_selected_by_name_without_yaml(tmp_path: Path, monkeypatch) -> None:
    """``learner=NAME`` for a learner in a plugin file: named by a ``plugins=`` override, or
    listed under the config's ``plugins:`` (found when the option is not), with no YAML; an
    unknown name gets one line naming the options and what to add."""
    import shutil

    from lfdkit.config import compose, compose_checked, config_dir
    from lfdkit.errors import ConfigError

    named = tmp_path / "named.py"
    named.write_text(SHORT_MEAN.format(name="tmp_named"))
    config = compose(["experiment=quick", f"plugins=['{named}']", "learner=tmp_named"])
    assert dict(config.learner) == {"name": "tmp_named", "progress": True, "n_points": 50}
    result = Pipeline.from_config(config).run()
    assert result.trajectories["generated"].shape[0] == 50

    listed = tmp_path / "listed.py"
    listed.write_text(SHORT_MEAN.format(name="tmp_listed"))
    conf = tmp_path / "conf"
    shutil.copytree(config_dir(), conf)
    main = (conf / "config.yaml").read_text()
    assert "\nplugins: []\n" in main
    (conf / "config.yaml").write_text(main.replace("\nplugins: []\n", f"\nplugins: ['{listed}']\n"))
    monkeypatch.setenv("LFDKIT_CONFIG_DIR", str(conf))
    assert "tmp_listed" not in LEARNERS
    config = compose(["experiment=quick", "learner=tmp_listed", "learner.n_points=60"])
    assert dict(config.learner) == {"name": "tmp_listed", "progress": True, "n_points": 60}

    with pytest.raises(ConfigError) as caught:
        compose_checked(["experiment=quick", "learner=tmp_nowhere"])
    message = str(caught.value)
    assert "\n" not in message and "Could not find 'learner/tmp_nowhere'" in message
    assert "'tmp_listed'" in message and "'mean'" in message  # the registered options
    assert "@LEARNERS.register('tmp_nowhere')" in message and "plugins=[" in message


def test_broken_plugin_is_reported_by_name(tmp_path: Path) -> None:
    broken = tmp_path / "broken.py"
    broken.write_text("import not_a_module_anywhere\n")
    with pytest.raises(PluginError, match=r"broken.py' failed to import: ModuleNotFoundError"):
        load_plugins([str(broken)])
    with pytest.raises(PluginError, match="not found"):
        load_plugins(["missing_plugin.py"])
    with pytest.raises(PluginError, match="plugin module 'no_such_module' failed to import"):
        load_plugins(["no_such_module"])


def test_entry_point_plugin(tmp_path: Path) -> None:
    (tmp_path / "ep_plugin_mod.py").write_text(PLUGIN.format(prefix="ep"))
    dist = tmp_path / "ep_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: ep-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[lfdkit.plugins]\nep = ep_plugin_mod\n")
    code = (
        "from lfdkit.discovery import load_plugins; from lfdkit.registry import FILTERS;"
        "load_plugins(); print('ep_flip' in FILTERS)"
    )
    env_path = f"{tmp_path}"
    out = subprocess.run(
        [sys.executable, "-c", f"import sys; sys.path.insert(0, {env_path!r}); {code}"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == "True"


def test_example_plugin_runs(cfg) -> None:
    result = Pipeline.from_config(cfg("preprocess=smooth")).run()
    assert "savgol" in FILTERS
    assert result.metrics["reproduction"]["dca"] > 0.95
    assert (project_root() / "plugins" / "savgol.py").is_file()


def test_import_and_discovery_stay_light() -> None:
    code = (
        "import sys, lfdkit; from lfdkit.discovery import load_plugins; load_plugins();"
        "heavy = [m for m in ('torch', 'robosuite', 'mujoco', 'dcor', 'tslearn', 'gmr',"
        " 'movement_primitives', 'scipy', 'numba', 'matplotlib', 'hydra') if m in sys.modules];"
        " print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
