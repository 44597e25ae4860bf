"""Every config option composes and builds; config file names match registry names."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from lfdkit.config import PLUGIN_GROUPS, config_dir, group_options, plugin_params
from lfdkit.discovery import load_plugins
from lfdkit.filters.chain import FilterChain
from lfdkit.registry import ALL, FILTERS, LEARNERS

load_plugins()  # the registries are parametrized over when this module is collected
CONF = config_dir()
REGISTRY_OF_GROUP = {r.group: r for r in ALL.values()}


def options(group: str) -> list[str]:
    """The group's options: its registered plugins and the presets in ``conf/<group>/``."""
    return group_options(group)


def named_plugin(cfg, group: str, option: str) -> str:
    return str(cfg(f"{group}={option}")[group]["name"])


@pytest.mark.parametrize("group", PLUGIN_GROUPS)
def test_every_plugin_has_its_option_and_presets_name_plugins(cfg, group: str) -> None:
    """``conf/<group>/<name>.yaml`` selects plugin ``name``; other options are presets of a
    registered plugin (``handwriting_3d`` is ``handwriting`` with ``as_3d: true``)."""
    registry = REGISTRY_OF_GROUP[group]
    assert set(registry.names()) <= set(options(group))
    for option in options(group):
        name = named_plugin(cfg, group, option)
        assert name in registry, f"conf/{group}/{option}.yaml names unregistered '{name}'"
        if option in registry:
            assert name == option, f"conf/{group}/{option}.yaml names '{name}'"


def test_every_group_has_a_default() -> None:
    defaults = yaml.safe_load((CONF / "config.yaml").read_text())["defaults"]
    chosen = {k: v for d in defaults if isinstance(d, dict) for k, v in d.items()}
    for group in (*PLUGIN_GROUPS, "preprocess"):
        assert group in chosen and chosen[group] in options(group), group
    assert chosen["experiment"] is None  # no preset: the plain run of the groups above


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
    # auto robots report the robot they chose
    assert plugin.registry_name == name or (name == "auto" and plugin.registry_name == "ur5e")


@pytest.mark.parametrize("option", options("experiment"))
def test_every_experiment_composes(cfg, option: str) -> None:
    config = cfg(f"experiment={option}")
    assert config.dataset.name in REGISTRY_OF_GROUP["dataset"]


@pytest.mark.parametrize(
    "group,name", [(g, n) for g in PLUGIN_GROUPS for n in REGISTRY_OF_GROUP[g].names()]
)
def test_plugin_option_is_its_config_dataclass(cfg, group: str, name: str) -> None:
    """Option ``<group>=<name>`` composes to exactly the fields of the plugin's config dataclass,
    with its defaults (a field without one is ``???``, which the user must set), no YAML file
    restates them, and every built-in plugin declares a dataclass with a doc per field."""
    import dataclasses

    from omegaconf import OmegaConf

    from lfdkit import schema

    assert not (CONF / group / f"{name}.yaml").exists(), f"conf/{group}/{name}.yaml restates it"
    node = OmegaConf.to_container(cfg(f"{group}={name}")[group], throw_on_missing=False)
    assert isinstance(node, dict) and node.pop("name") == name
    cls = REGISTRY_OF_GROUP[group].get(name)
    assert not cls.signature_config, f"{cls.__name__} declares no config dataclass"
    defaults = schema.defaults(cls.Config)
    assert set(node) == set(defaults), f"{group}={name} vs {cls.Config.__name__}"
    for key, default in defaults.items():
        expected = "???" if default is dataclasses.MISSING else default
        assert node[key] == expected, f"{group}.{key}: composed {node[key]!r}, code {default!r}"
    for field in dataclasses.fields(cls.Config):
        assert field.metadata.get("doc"), f"{cls.Config.__name__}.{field.name} has no doc"


def test_a_default_is_written_once(cfg) -> None:
    """A default changed in a config dataclass alone (a temporary subclass, registered under a
    temporary name) is the composed config's, with no YAML written; a preset that inherits a
    plugin's option (``learner=gan_paper``) follows the dataclass where it names nothing."""
    from dataclasses import dataclass

    from hydra.core.config_store import ConfigStore

    from lfdkit.learners.gan.config import GanConfig
    from lfdkit.learners.mean import MeanConfig, MeanLearner
    from lfdkit.schema import param

    @dataclass(frozen=True)
    class LongerMean(MeanConfig):
        n_points: int | None = param(77, "samples of the learnt mean", ge=2)

    @LEARNERS.register("tmp_longer_mean", LongerMean)
    class LongerMeanLearner(MeanLearner):
        config: LongerMean

    try:
        before = sorted(CONF.rglob("*.yaml"))
        assert cfg("learner=tmp_longer_mean").learner.n_points == 77
        assert cfg("learner=mean").learner.n_points is None
        assert sorted(CONF.rglob("*.yaml")) == before  # nothing written
    finally:
        del LEARNERS._entries["tmp_longer_mean"]
        ConfigStore.instance().repo["learner"].pop("tmp_longer_mean.yaml", None)

    @dataclass(frozen=True)
    class PatientGan(GanConfig):
        patience: int = param(33, "epochs of the early-stopping window", ge=1)

    gan = LEARNERS.get("gan")
    try:
        gan.Config = PatientGan  # patched in: the built-in option, made from it again
        assert cfg("learner=gan").learner.patience == 33
        assert cfg("learner=gan_paper").learner.patience == 33  # gan_paper names no patience
    finally:
        gan.Config = GanConfig
    assert cfg("learner=gan").learner.patience == 20


def test_a_default_no_config_can_hold_names_the_plugin(cfg) -> None:
    """A default OmegaConf cannot hold (an object) stops composing with one line naming the
    plugin and the option, not a traceback from Hydra."""
    from dataclasses import dataclass

    from lfdkit.errors import PluginError
    from lfdkit.learners.mean import MeanLearner
    from lfdkit.schema import Config, param

    @dataclass(frozen=True)
    class ObjectConfig(Config):
        thing: object = param(object(), "an object, which no YAML holds")

    @LEARNERS.register("tmp_object_default", ObjectConfig)
    class ObjectLearner(MeanLearner):
        config: ObjectConfig

    try:
        with pytest.raises(PluginError, match=r"learner 'tmp_object_default'.*learner=tmp_object"):
            cfg()
    finally:
        del LEARNERS._entries["tmp_object_default"]
    assert cfg().learner.name == "mean"


@pytest.mark.parametrize(
    "old,new", [("learner.checkpoint", "checkpoint.load"), ("learner.resume", "checkpoint.resume")]
)
def test_the_moved_checkpoint_keys_name_their_new_spelling(old: str, new: str) -> None:
    from lfdkit.config import compose, compose_checked
    from lfdkit.errors import ConfigError

    with pytest.raises(ConfigError, match=rf"^{old} is now {new}: give {new}=\.\.\.$"):
        compose_checked(["experiment=quick", f"{old}=x"])
    assert compose(["experiment=quick", f"{new}=x"]).checkpoint[new.split(".")[1]] == "x"
