"""Every config option composes and builds; config file names match registry names."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from lfdkit.config import PLUGIN_GROUPS, config_dir, plugin_params
from lfdkit.discovery import load_plugins
from lfdkit.filters.chain import FilterChain
from lfdkit.registry import ALL, FILTERS

CONF = config_dir()
REGISTRY_OF_GROUP = {r.group: r for r in ALL.values()}


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


@pytest.mark.parametrize("group", PLUGIN_GROUPS)
def test_file_names_equal_registry_names(group: str) -> None:
    registry = REGISTRY_OF_GROUP[group]
    assert set(options(group)) == set(registry.names())
    for name in options(group):
        node = yaml.safe_load((CONF / group / f"{name}.yaml").read_text())
        assert node["name"] == name, f"conf/{group}/{name}.yaml names '{node['name']}'"


def test_every_group_has_a_default() -> None:
    defaults = yaml.safe_load((CONF / "config.yaml").read_text())["defaults"]
    chosen = {k: v for d in defaults if isinstance(d, dict) for k, v in d.items()}
    for group in (*PLUGIN_GROUPS, "preprocess", "experiment"):
        assert group in chosen and chosen[group] in options(group), group


@pytest.mark.parametrize("name", options("preprocess"))
def test_every_preprocess_chain_builds(cfg, name: str) -> None:
    config = cfg(f"preprocess={name}")
    load_plugins([str(p) for p in config.preprocess.get("plugins", [])])
    chain = FilterChain.from_config(config.preprocess.filters)
    for _, step in chain:
        assert step.registry_name in FILTERS


@pytest.mark.parametrize("group,option", [(g, o) for g in PLUGIN_GROUPS for o in options(g)])
def test_every_option_composes_and_builds(cfg, group: str, option: str, tmp_path: Path) -> None:
    overrides = [f"{group}={option}"]
    if (group, option) == ("dataset", "files"):
        overrides.append(f"dataset.path={tmp_path}")
    config = cfg(*overrides)
    name, params = plugin_params(group, config[group])
    plugin = REGISTRY_OF_GROUP[group].build(name, params)
    assert plugin.registry_name == option


@pytest.mark.parametrize("option", options("experiment"))
def test_every_experiment_composes(cfg, option: str) -> None:
    config = cfg(f"experiment={option}")
    assert config.dataset.name in REGISTRY_OF_GROUP["dataset"]
