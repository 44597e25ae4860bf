"""Where the configs live, composing them outside the CLI, and turning nodes into parameters."""

from __future__ import annotations

import dataclasses
import os
import re
import secrets
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from lfdkit.errors import ConfigError, PluginError, one_line
from lfdkit.registry import RESERVED_KEYS

#: Config groups whose options are registered plugins (option == ``name:`` == registry name,
#: made by :func:`store_plugin_options`) and presets of them (``conf/<group>/*.yaml``).
PLUGIN_GROUPS = ("dataset", "representation", "learner", "generaliser", "robot")
#: Keys that moved, by their new spelling (``lfdkit learner.resume=true`` says to give
#: ``checkpoint.resume=true``).
MOVED_KEYS = {"learner.checkpoint": "checkpoint.load", "learner.resume": "checkpoint.resume"}


#: Values Hydra's override grammar reads as they are: anything else is quoted by :func:`hydra_quote`.
_PLAIN_VALUE = re.compile(r"[A-Za-z0-9_./:+@%-]+")


def hydra_quote(value: object) -> str:
    """``value`` written for an override (``key=VALUE``) so that Hydra reads it back as it is:
    quoted (``'a,b (copy)/r1'``) when it holds a character of the override grammar (a comma
    would make a sweep, a space or parenthesis a syntax error), a quote or a backslash before
    a quote escaped, and ``${`` escaped so that OmegaConf does not resolve it. Quote the whole
    override for the shell too (``shlex.quote``)."""
    text = str(value)
    if _PLAIN_VALUE.fullmatch(text):
        return text
    escaped = re.sub(r"(\\*)('|$)", lambda m: 2 * m.group(1) + ("\\'" if m.group(2) else ""), text)
    return "'" + escaped.replace("${", "\\${") + "'"


def override(key: str, value: object) -> str:
    """``key=VALUE`` with the value :func:`hydra_quote`-d."""
    return f"{key}={hydra_quote(value)}"


def _run_id() -> str:
    """Six random hex digits: the suffix of run dirs (``${lfdkit.run_id:}`` in the configs)."""
    return secrets.token_hex(3)


def register_resolvers() -> None:
    """Register lfdkit's OmegaConf resolvers (``lfdkit.run_id``, ``lfdkit.under``); idempotent.

    ``use_cache``: one value per config, which Hydra copies into every job of a multirun (as
    it does for ``now``), so the driver and remote workers agree on the sweep dir.
    """
    from omegaconf import OmegaConf

    if not OmegaConf.has_resolver("lfdkit.run_id"):
        OmegaConf.register_new_resolver("lfdkit.run_id", _run_id, use_cache=True)
    if not OmegaConf.has_resolver("lfdkit.under"):
        OmegaConf.register_new_resolver("lfdkit.under", _under)


def _under(study: Any) -> str:
    """``"<study>/"`` for a named study (an experiment preset's), else ``""``: the prefix of
    its run and sweep dirs under ``outputs/`` and ``outputs/multirun/``."""
    return "" if study in (None, "") else f"{study}/"


def project_root() -> Path:
    """The folder holding ``conf/`` and ``plugins/`` (the repository of an editable install)."""
    return Path(__file__).resolve().parent.parent


def config_dir() -> Path:
    """``$LFDKIT_CONFIG_DIR`` if set, else the project's ``conf/``."""
    override = os.environ.get("LFDKIT_CONFIG_DIR")
    folder = Path(override) if override else project_root() / "conf"
    if not (folder / "config.yaml").is_file():
        raise ConfigError(
            f"no config.yaml in {folder}; install lfdkit from its repository "
            "(pip install -e .) or set LFDKIT_CONFIG_DIR"
        )
    return folder


def option_node(group: str, name: str) -> dict[str, Any]:
    """The config node of option ``name`` of the plugin group ``group``: ``name:`` and each
    field of the plugin's config dataclass with its default (``???``, which must be set, for a
    field without one). Presets in ``conf/<group>/`` name only what differs from it."""
    from lfdkit.registry import config_of, registry_of_group
    from lfdkit.schema import defaults

    fields = defaults(config_of(registry_of_group(group).get(name)))
    return {
        "name": name,
        **{k: "???" if v is dataclasses.MISSING else v for k, v in fields.items()},
    }


def store_plugin_options() -> None:
    """Every registered plugin of a plugin group (:data:`PLUGIN_GROUPS`) as that group's option
    in Hydra's ConfigStore (``learner=gan``), made from its config dataclass by
    :func:`option_node`: the dataclass is the one place a default is written. Idempotent (a
    stored option is replaced); call it after the plugins are imported, before composing."""
    from hydra.core.config_store import ConfigStore

    from lfdkit.registry import registry_of_group

    store = ConfigStore.instance()
    for group in PLUGIN_GROUPS:
        registry = registry_of_group(group)
        for name in registry.names():
            node = option_node(group, name)
            try:
                store.store(group=group, name=name, node=node)
            except Exception as err:  # a default OmegaConf cannot hold (a Path, an object)
                raise PluginError(
                    f"{registry.kind} '{name}': its defaults {node} cannot make the config "
                    f"option {group}={name} ({type(err).__name__}: {one_line(err)}); give its "
                    "config fields YAML values (numbers, strings, booleans, lists, null)"
                ) from err


def override_plugins(overrides: Sequence[str]) -> list[str]:
    """The entries of a ``plugins=[...]`` (or ``+plugins=``, ``GROUP.plugins=``) override."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    wanted = [o for o in overrides if o.split("=", 1)[0].lstrip("+~").endswith("plugins")]
    try:
        parsed = OverridesParser.create().parse_overrides(wanted)
    except HydraException:
        return []  # composing says what is wrong with it
    entries: list[str] = []
    for item in parsed:
        if item.key_or_group.split(".")[-1] != "plugins" or item.is_sweep_override():
            continue
        value = item.value()
        entries += [str(v) for v in value] if isinstance(value, list) else [str(value)]
    return entries


def prepare_options(overrides: Sequence[str] = ()) -> None:
    """Import the plugins (built-ins, entry points, a ``plugins=[...]`` override) and store
    their options (:func:`store_plugin_options`): what composing ``overrides`` needs first."""
    from lfdkit.discovery import load_plugins

    register_resolvers()
    load_plugins(override_plugins(overrides))
    store_plugin_options()


def compose(overrides: Sequence[str] = (), config_name: str = "config") -> Any:
    """Compose the run config as the CLI would, for the Python API and tests.

    ``compose(["learner=mean", "dataset.shape=A"])`` returns an OmegaConf ``DictConfig``. The
    plugins a ``plugins=[...]`` override names are imported first; when an option is not
    found, so are those the config lists under ``plugins:``, and the config is composed again
    (``learner=median`` with a ``median`` learner in a file the config lists).
    """
    from hydra.errors import MissingConfigException

    from lfdkit.discovery import load_plugins

    prepare_options(overrides)
    try:
        return _compose(overrides, config_name)
    except MissingConfigException:
        listed = _listed_plugins(overrides, config_name)
        if not listed:
            raise
    load_plugins(listed)
    store_plugin_options()
    return _compose(overrides, config_name)


def _compose(overrides: Sequence[str], config_name: str) -> Any:
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    with initialize_config_dir(str(config_dir()), version_base="1.3"):
        return hydra_compose(config_name, overrides=list(overrides))


def _listed_plugins(overrides: Sequence[str], config_name: str) -> list[str]:
    """The ``plugins:`` entries of the config composed without the overrides that pick a
    plugin group's option (one of them names a plugin not imported yet)."""
    picks = tuple(f"{group}=" for group in PLUGIN_GROUPS)
    rest = [o for o in overrides if not o.lstrip("+~").startswith(picks)]
    try:
        return plugin_entries(_compose(rest, config_name))
    except Exception:  # the rest does not compose either: the first error is the one to show
        return []


def group_options(group: str) -> list[str]:
    """Every option of config group ``group``: its registered plugins (for a plugin group)
    and the presets in ``conf/<group>/``; call :func:`prepare_options` first."""
    from lfdkit.registry import registry_of_group

    presets = {p.stem for p in (config_dir() / group).glob("*.yaml")}
    names = set(registry_of_group(group).names()) if group in PLUGIN_GROUPS else set()
    return sorted(presets | names)


def compose_checked(overrides: Sequence[str] = (), config_name: str = "config") -> Any:
    """:func:`compose`, with Hydra's and OmegaConf's errors raised as one-line ConfigErrors."""
    from hydra.errors import HydraException, MissingConfigException
    from omegaconf.errors import OmegaConfBaseException

    from lfdkit.names import did_you_mean

    try:
        return compose(overrides, config_name)
    except MissingConfigException as err:
        message = str(err).splitlines()[0]
        options = list(getattr(err, "options", None) or [])
        missing = str(getattr(err, "missing_cfg_file", "") or "").rsplit("/", 1)[-1]
        hint = did_you_mean(missing, options) if missing else ""
        group = str(getattr(err, "missing_cfg_file", "") or "").rpartition("/")[0]
        raise ConfigError(
            f"{message}.{hint} Available options: {options}{how_to_add(group, missing)}"
        ) from err
    except (HydraException, OmegaConfBaseException) as err:
        message = " ".join(str(err).split())
        unknown = _unknown_key(message)
        if unknown is not None:
            message = _unknown_key_message(unknown, overrides, config_name)
        raise ConfigError(message) from err


def how_to_add(group: str, name: str) -> str:
    """How to add option ``name`` to the plugin group ``group`` ('' for other groups)."""
    from lfdkit.registry import registry_of_group

    if group not in PLUGIN_GROUPS or not name:
        return ""
    kind = registry_of_group(group).kind
    return (
        f". To add '{name}', register a class with @{kind.upper()}S.register('{name}') in a file "
        f"the config lists under 'plugins:' (or give plugins=[path/to/file.py]), or write a "
        f"preset conf/{group}/{name}.yaml"
    )


def _unknown_key(message: str) -> str | None:
    """The dotted key of Hydra's "Could not override 'a.b'" (a key the config lacks)."""
    prefix = "Could not override '"
    if not message.startswith(prefix):
        return None
    return message[len(prefix) :].split("'", 1)[0]


def _unknown_key_message(key: str, overrides: Sequence[str], config_name: str) -> str:
    """``dataset has no key 'shap'. Did you mean 'dataset.shape'? Its keys: [...]``."""
    from omegaconf import DictConfig

    from lfdkit.names import did_you_mean

    if key in MOVED_KEYS:
        return f"{key} is now {MOVED_KEYS[key]}: give {MOVED_KEYS[key]}=..."
    rest = [o for o in overrides if not o.split("=", 1)[0].lstrip("~+").startswith(key)]
    parent_key, _, leaf = key.rpartition(".")
    try:
        node: Any = compose(rest, config_name)
        for part in filter(None, parent_key.split(".")):
            node = node[part]
    except Exception:  # the rest does not compose either: say what Hydra said
        return f"Could not override '{key}': no such key in the config"
    keys = sorted(str(k) for k in node) if isinstance(node, DictConfig) else []
    where = f"'{parent_key}'" if parent_key else "the config"
    hint = did_you_mean(leaf, keys, f"{parent_key}." if parent_key else "")
    return (
        f"{where} has no key '{leaf}'.{hint} Its keys: {keys} (a new key needs a leading '+': "
        f"+{key}=...)"
    )


def to_plain(node: Any) -> Any:
    """A DictConfig/ListConfig as plain Python (dicts, lists, scalars), resolved."""
    from omegaconf import DictConfig, ListConfig, OmegaConf

    if isinstance(node, (DictConfig, ListConfig)):
        try:
            return OmegaConf.to_container(node, resolve=True, throw_on_missing=True)
        except Exception as err:  # MissingMandatoryValue, InterpolationResolutionError
            detail = str(err).splitlines()[0]
            raise ConfigError(
                f"config value missing or unresolvable: {detail} (set it on the command line, "
                "e.g. dataset.path=FOLDER)"
            ) from err
    return node


def plugin_params(group: str, node: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    """``(registry name, constructor parameters)`` of a group node."""
    node = dict(to_plain(node) or {})
    if "name" not in node:
        raise ConfigError(f"config group '{group}' has no 'name:' key naming the plugin")
    name = str(node["name"])
    return name, {k: v for k, v in node.items() if k not in RESERVED_KEYS}


def plugin_entries(cfg: Any) -> list[str]:
    """Every ``plugins:`` entry of the config: top level and inside each group node."""
    plain = to_plain(cfg)

    def listed(value: Any) -> list[Any]:  # plugins=my_file.py: one entry, not its letters
        return [value] if isinstance(value, str) else list(value or [])

    entries = listed(plain.get("plugins"))
    for group in (*PLUGIN_GROUPS, "preprocess"):
        node = plain.get(group) or {}
        if isinstance(node, dict):
            entries += listed(node.get("plugins"))
    return [str(e) for e in entries]
