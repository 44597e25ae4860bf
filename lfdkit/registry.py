"""Name -> class registries, one per pipeline interface.

Register an implementation with its config dataclass (:mod:`lfdkit.schema`)::

    from lfdkit.registry import FILTERS

    @FILTERS.register("savgol", SavgolConfig)
    class SavgolFilter(Filter):
        config: SavgolConfig

``FILTERS.build("savgol", {"window": 21})`` builds the config from the parameters (keys, types
and ranges checked there, so a typo or a bad value names the key, the plugin and what was
expected) and the plugin from the config. A class registered without a config (a plugin written
as ``def __init__(self, window: int = 11)``) gets one made from its constructor's signature,
checked the same way.
"""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable, Iterator, Mapping
from typing import Any, Generic, TypeVar

from lfdkit.errors import ConfigError, PluginError
from lfdkit.names import closest, did_you_mean
from lfdkit.schema import MAX_INT, MAX_SEED, Config, from_signature, value_problem

if typing.TYPE_CHECKING:  # for the annotations only: importing lfdkit.registry stays light
    from lfdkit.datasets.base import Dataset
    from lfdkit.filters.base import Filter
    from lfdkit.generalisers.base import Generaliser
    from lfdkit.learners.base import Learner
    from lfdkit.metrics.base import Metric
    from lfdkit.representations.base import Representation
    from lfdkit.robots.base import Robot

T = TypeVar("T")

#: Keys of a config node that describe the plugin, not its parameters.
RESERVED_KEYS = ("name", "plugins")
__all__ = [
    "MAX_INT",
    "MAX_SEED",
    "Registry",
    "closest",
    "config_of",
    "did_you_mean",
    "value_problem",
]


def _where(obj: object) -> str:
    try:
        path = inspect.getsourcefile(obj)  # type: ignore[arg-type]
        line = inspect.getsourcelines(obj)[1]  # type: ignore[arg-type]
        return f"{path}:{line}"
    except (OSError, TypeError):
        return getattr(obj, "__module__", "<unknown>")


class Registry(Generic[T]):
    """A mapping from names to implementations of one interface."""

    def __init__(self, kind: str, group: str) -> None:
        self.kind = kind  # human name, e.g. "filter"
        self.group = group  # config group, e.g. "preprocess" or "learner"
        self._entries: dict[str, type[T]] = {}

    def register(
        self, name: str, config: type[Config] | None = None
    ) -> Callable[[type[T]], type[T]]:
        """Class decorator adding ``cls`` under ``name`` with its ``config`` dataclass (without
        one: the class's inherited config if it adds no constructor of its own, else one made
        from its constructor's signature); a name already taken raises."""
        if not name or not name.replace("_", "").replace("-", "").isalnum():
            raise PluginError(f"{self.kind} name {name!r} must be letters, digits, '_' or '-'")

        def decorator(cls: type[T]) -> type[T]:
            old = self._entries.get(name)
            same = (
                old is not None
                and old.__module__ == cls.__module__
                and old.__qualname__ == cls.__qualname__
            )
            if old is not None and not same:
                raise PluginError(
                    f"{self.kind} '{name}' is already registered by {old.__module__}."
                    f"{old.__qualname__} at {_where(old)}; cannot register "
                    f"{cls.__module__}.{cls.__qualname__} at {_where(cls)} under the same name. "
                    "Pick another name."
                )
            self._entries[name] = cls
            cls.registry_name = name  # type: ignore[attr-defined]
            cls.registry_kind = self.kind  # type: ignore[attr-defined]
            owner = f"{self.kind} '{name}'"
            if config is not None:
                cls.Config = config  # type: ignore[attr-defined]
                cls.signature_config = False  # type: ignore[attr-defined]
                if "owner" not in vars(config):
                    config.owner = owner
                if "key_prefix" not in vars(config):
                    config.key_prefix = self.key_prefix(name)
                if "precision" not in vars(config):
                    config.precision = getattr(cls, "precision", "float64")
            elif _own_constructor(cls) or not hasattr(cls, "Config"):
                cls.Config = from_signature(cls, owner)  # type: ignore[attr-defined]
                cls.Config.key_prefix = self.key_prefix(name)  # type: ignore[attr-defined]
                cls.Config.precision = getattr(cls, "precision", "float64")  # type: ignore[attr-defined]
                cls.signature_config = True  # type: ignore[attr-defined]
            return cls

        return decorator

    def key_prefix(self, name: str) -> str:
        """The prefix of plugin ``name``'s parameters on the command line: ``learner.`` for a
        group that holds one plugin, ``preprocess.filters.mad.`` for a filter of the chain."""
        return f"{self.group}.filters.{name}." if self.kind == "filter" else f"{self.group}."

    def get(self, name: str) -> type[T]:
        """The class registered as ``name``; an unknown name lists what is available."""
        try:
            return self._entries[str(name)]
        except KeyError:
            raise PluginError(self._unknown_message(str(name))) from None

    def _unknown_message(self, name: str) -> str:
        names = sorted(self._entries)
        hint = did_you_mean(name, names)
        return (
            f"unknown {self.kind} '{name}'.{hint} Available {self.kind}s: {names}. "
            f"To add one, register a class with @{self.kind.upper()}S.register('{name}') in a "
            "module listed under 'plugins:' in the config (see docs/plugins.md, 'Writing plugins')."
        )

    def build(self, name: str, params: Mapping[str, Any] | None = None) -> T:
        """Instantiate ``name`` with ``params``, checked by its config dataclass first."""
        cls = self.get(name)
        config = config_of(cls).from_params(dict(params or {}), f"{self.kind} '{name}'")
        try:
            if not getattr(cls, "signature_config", True):
                return cls(config)  # type: ignore[call-arg]
            plugin = cls(**config.to_dict())
            if not hasattr(plugin, "config"):
                plugin.config = config  # type: ignore[attr-defined]
            return plugin
        except ConfigError:
            raise
        except (TypeError, ValueError) as err:
            raise ConfigError(f"{self.kind} '{name}': {err}") from err

    def names(self) -> list[str]:
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {self.names()})"


def _own_constructor(cls: type) -> bool:
    """Whether ``cls`` defines a constructor with parameters of its own rather than taking a
    config (a constructor of ``*args, **params`` only passes them on to a config-taking base)."""
    for klass in cls.__mro__:
        if "Config" in vars(klass) and not vars(klass).get("signature_config", False):
            return False  # a config-taking base comes first
        init = vars(klass).get("__init__")
        if init is None:
            continue
        if klass is object or klass.__module__ == "lfdkit.plugin":
            return False
        parameters = list(inspect.signature(init).parameters.values())[1:]
        if all(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in parameters):
            continue
        return True
    return False


def config_of(cls: type) -> type[Config]:
    """The config dataclass a registered class is built from."""
    config = getattr(cls, "Config", None)
    if config is None:
        raise PluginError(f"{cls.__qualname__} has no config; register it with a registry")
    return config  # type: ignore[no-any-return]


DATASETS: Registry[Dataset] = Registry("dataset", "dataset")
FILTERS: Registry[Filter] = Registry("filter", "preprocess")
REPRESENTATIONS: Registry[Representation] = Registry("representation", "representation")
LEARNERS: Registry[Learner] = Registry("learner", "learner")
GENERALISERS: Registry[Generaliser] = Registry("generaliser", "generaliser")
ROBOTS: Registry[Robot] = Registry("robot", "robot")
METRICS: Registry[Metric] = Registry("metric", "metrics")

#: Every registry, keyed by its kind.
ALL: dict[str, Registry[Any]] = {
    r.kind: r for r in (DATASETS, FILTERS, REPRESENTATIONS, LEARNERS, GENERALISERS, ROBOTS, METRICS)
}


def registry_of_group(group: str) -> Registry[Any]:
    """The registry whose plugins config group ``group`` chooses (``"learner"``: LEARNERS)."""
    for registry in ALL.values():
        if registry.group == group:
            return registry
    raise PluginError(f"no registry fills config group '{group}'; groups: {groups()}")


def groups() -> list[str]:
    """The config groups of every registry."""
    return [registry.group for registry in ALL.values()]
