"""Name -> class registries, one per pipeline interface.

Register an implementation with a decorator::

    from lfdkit.registry import FILTERS

    @FILTERS.register("savgol")
    class SavgolFilter(Filter):
        def __init__(self, window: int = 11, order: int = 3): ...

``FILTERS.build("savgol", {"window": 21})`` checks the keys and simple types of the parameters
against the constructor's signature before calling it, so a typo or a wrong type names the key,
the plugin and what was expected. The same check holds every value to what numpy and torch can
take, whatever the plugin: numbers (also inside lists) must be finite, integers must fit in 64
bits, and a ``seed`` (or ``*_seed``) must lie in ``[0, 2**32 - 1]``. Ranges that depend on the
plugin (``width >= 1``) are the constructor's to check.
"""

from __future__ import annotations

import collections.abc as cabc
import difflib
import inspect
import math
import types
import typing
from collections.abc import Callable, Iterator, Mapping
from typing import Any, Generic, TypeVar

from lfdkit.errors import ConfigError, PluginError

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
#: The largest integer numpy's default integers (int64) hold.
MAX_INT = 2**63 - 1
#: The largest seed every random generator lfdkit uses accepts (numpy's legacy ``seed``).
MAX_SEED = 2**32 - 1


def closest(name: str, options: cabc.Iterable[str]) -> str | None:
    """The option most like ``name`` (case-insensitive), or ``None`` if none is close."""
    lowered = {option.lower(): option for option in options}
    match = difflib.get_close_matches(name.lower(), list(lowered), n=1)
    return lowered[match[0]] if match else None


def did_you_mean(name: str, options: cabc.Iterable[str], prefix: str = "") -> str:
    """`` Did you mean '<prefix><closest option>'?``, or ``""`` when no option is close."""
    close = closest(name, options)
    return f" Did you mean '{prefix}{close}'?" if close else ""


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

    def register(self, name: str) -> Callable[[type[T]], type[T]]:
        """Class decorator adding ``cls`` under ``name``; a name already taken raises."""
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
            return cls

        return decorator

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
            "module listed under 'plugins:' in the config (see README, 'Writing a plugin')."
        )

    def build(self, name: str, params: Mapping[str, Any] | None = None) -> T:
        """Instantiate ``name`` with ``params`` after checking them against its signature."""
        cls = self.get(name)
        checked = check_params(cls, name, self.kind, dict(params or {}))
        try:
            return cls(**checked)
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


def _type_name(annotation: Any) -> str:
    """What a type hint asks for, in words: ``one of ['time', 'arc_length']``, ``float or None``."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is typing.Literal:
        return f"one of {list(args)}"
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(arg) for arg in args)
    if origin in (list, tuple, cabc.Sequence):
        return f"a list of {_type_name(args[0])}" if args else "a list"
    if annotation is type(None):
        return "None"
    return getattr(annotation, "__name__", None) or str(annotation).replace("typing.", "")


def _matches(value: Any, annotation: Any) -> bool:
    """Loose runtime check of a config value against a type hint (simple types only)."""
    if annotation is inspect.Parameter.empty or annotation is Any:
        return True
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        return any(_matches(value, arg) for arg in typing.get_args(annotation))
    if origin is typing.Literal:
        return value in typing.get_args(annotation)
    if annotation is type(None):
        return value is None
    if annotation is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if annotation is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if annotation is bool:
        return isinstance(value, bool)
    if annotation is str:
        return isinstance(value, str)
    if origin in (list, tuple, cabc.Sequence):
        if not isinstance(value, (list, tuple)):
            return False
        args = typing.get_args(annotation)
        return not args or all(_matches(v, args[0]) for v in value)
    if origin in (dict, cabc.Mapping):
        return isinstance(value, dict)
    return True


def value_problem(key: str, value: Any) -> str | None:
    """Why ``value`` cannot be given to numpy or torch as config key ``key`` (``None``: it
    can): a NaN or infinite number, an integer beyond 64 bits, a seed outside
    ``[0, 2**32 - 1]``; list and mapping elements are checked one by one."""
    if isinstance(value, (list, tuple, dict)):
        items = value.items() if isinstance(value, dict) else enumerate(value)
        for index, element in items:
            problem = value_problem(key, element)
            if problem:
                return f"(element {index!r}) {problem}"
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if isinstance(value, float) and not math.isfinite(value):
        return "is not a finite number; give a real value"
    if key == "seed" or key.endswith("_seed"):
        if not 0 <= value <= MAX_SEED or not float(value).is_integer():
            return f"should be an integer in [0, {MAX_SEED}]"
    elif isinstance(value, int) and abs(value) > MAX_INT:
        return f"does not fit in 64 bits; give an integer within +-{MAX_INT}"
    return None


def check_params(cls: type, name: str, kind: str, params: dict[str, Any]) -> dict[str, Any]:
    """Validate ``params`` against ``cls.__init__``; return them with ints widened to floats."""
    init = cls.__init__  # type: ignore[misc]
    signature = inspect.signature(init)
    try:
        hints = typing.get_type_hints(init)
    except Exception:  # unresolvable forward references: skip type checks
        hints = {}
    accepted = {
        key: p
        for key, p in signature.parameters.items()
        if key != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    }
    takes_kwargs = any(p.kind is p.VAR_KEYWORD for p in signature.parameters.values())
    out: dict[str, Any] = {}
    for key, value in params.items():
        if key not in accepted and not takes_kwargs:
            hint = did_you_mean(key, accepted)
            raise ConfigError(
                f"{kind} '{name}' has no parameter '{key}'.{hint} "
                f"Its parameters: {sorted(accepted)}"
            )
        hint_type = hints.get(key, inspect.Parameter.empty)
        if key in accepted and not _matches(value, hint_type):
            raise ConfigError(
                f"{kind} '{name}': parameter '{key}' = {value!r} should be {_type_name(hint_type)}"
            )
        problem = value_problem(key, value)
        if problem:
            raise ConfigError(f"{kind} '{name}': parameter '{key}' = {value!r} {problem}")
        if hint_type is float and isinstance(value, int):
            value = float(value)
        out[key] = value
    missing = [
        key
        for key, p in accepted.items()
        if p.default is inspect.Parameter.empty and key not in out
    ]
    if missing:
        raise ConfigError(f"{kind} '{name}' needs parameter(s) {missing}; set them in the config")
    return out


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
