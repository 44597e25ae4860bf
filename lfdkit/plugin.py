"""What every registered plugin has, whatever its interface.

Each interface (``Dataset``, ``Filter``, ``Representation``, ``Learner``, ``Generaliser``,
``Robot``) derives from :class:`Plugin`, so the pipeline calls the optional hooks below on any
plugin without looking them up; a plugin overrides those it needs.

A plugin's parameters are its config dataclass (:mod:`lfdkit.schema`), registered with it:
``Plugin(config)`` or ``Plugin(**params)`` (checked against the dataclass) both work, and the
plugin reads them from ``self.config``. The config is frozen: ``plugin.replace(epochs=5)``
makes a plugin with other values.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Generic, Self, TypeVar

from lfdkit.schema import Config

if TYPE_CHECKING:
    from lfdkit.pipeline import RunResult


T = TypeVar("T")


class Forward(Generic[T]):
    """An attribute of an object the owner holds, read as the owner's own and typed:
    ``max_speed: Forward[float] = Forward()`` reads ``self.config.max_speed`` (a plugin's
    parameter its code uses often; change it with :meth:`Plugin.replace`), and
    ``Forward("stages", settable=True)`` reads and writes ``self.stages.<name>`` (the
    pipeline's stages)."""

    def __init__(self, holder: str = "config", settable: bool = False) -> None:
        self.holder, self.settable = holder, settable

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, owner: type | None = None) -> T:
        if obj is None:  # read on the class (help(), documentation tools)
            return self  # type: ignore[return-value]
        return getattr(getattr(obj, self.holder), self.name)

    def __set__(self, obj: Any, value: T) -> None:
        if not self.settable:
            raise AttributeError(
                f"{type(obj).__name__}.{self.name} is a parameter: make a plugin with another "
                f"value with .replace({self.name}=...)"
            )
        setattr(getattr(obj, self.holder), self.name, value)


class Plugin:
    """A registered implementation of one of lfdkit's interfaces.

    Attributes:
        registry_name: the name it was registered under (set by ``Registry.register``).
        Config: its config dataclass (set by ``Registry.register``; none: no parameters).
        config: its parameters, an instance of ``Config``.
    """

    registry_name: str = ""
    #: The interface's name in messages (``"filter"``; set by ``Registry.register``).
    registry_kind: str = "plugin"
    Config: ClassVar[type[Config]] = Config
    #: Whether ``Config`` was made from a constructor's signature (a plugin that declares none).
    signature_config: ClassVar[bool] = False
    #: The floating-point type the plugin computes in: ``float32`` holds its float parameters
    #: to float32's range (:func:`lfdkit.schema.precision_problem`).
    precision: ClassVar[str] = "float64"

    def __init__(self, *args: Any, **params: Any) -> None:
        """``Plugin(config)`` takes an instance of the plugin's ``Config``; ``Plugin(**params)``
        (or positional values, in the order of the config's fields) builds it: unknown keys,
        wrong types and out-of-range values raise ConfigError."""
        wanted = type(self).Config
        if len(args) == 1 and isinstance(args[0], Config) and not params:
            if not isinstance(args[0], wanted):
                raise TypeError(
                    f"{type(self).__name__} takes a {wanted.__name__}, got {type(args[0]).__name__}"
                )
            self.config = args[0]
            return
        names = [f.name for f in dataclasses.fields(wanted) if f.init]
        if len(args) > len(names):
            raise TypeError(
                f"{type(self).__name__} takes at most {len(names)} positional parameters "
                f"({names}), got {len(args)}"
            )
        for name, value in zip(names, args, strict=False):
            if name in params:
                raise TypeError(f"{type(self).__name__} got two values for '{name}'")
            params[name] = value
        self.config = wanted.from_params(params, f"{self.registry_kind} '{self.registry_name}'")

    if not TYPE_CHECKING:  # for the type checker, parameters are read from self.config

        def __getattr__(self, name: str) -> Any:
            """A parameter reads as an attribute too (``filter.window``): the config's value."""
            config = self.__dict__.get("config")
            if config is not None and name in _field_names(type(config)):
                return getattr(config, name)
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        """A parameter is not set as an attribute (``gan.epochs = 5`` raises): the config is
        frozen and checked as a whole, and a plugin built from it may hold what it derived
        from the old value. :meth:`replace` makes a plugin with other values. A plugin
        registered without a config (its constructor's parameters) owns its attributes."""
        config = self.__dict__.get("config")
        if (
            config is not None
            and not type(self).signature_config
            and name in _field_names(type(config))
        ):
            raise AttributeError(
                f"{type(self).__name__}.{name} is a parameter of its frozen config; make a "
                f"{self.registry_kind} with another value with .replace({name}=...)"
            )
        object.__setattr__(self, name, value)

    def replace(self, **changes: Any) -> Self:
        """A new plugin of this class whose parameters are this one's with ``changes``
        (``gan.replace(epochs=5)``), checked as any; this one is left as it is, and nothing it
        fitted or built is carried over."""
        config = dataclasses.replace(self.config, **changes)
        if not type(self).signature_config:
            return type(self)(config)
        made = type(self)(**config.to_dict())
        if "config" not in made.__dict__:
            made.config = config
        return made

    def output_points(self, n_points: int) -> int:
        """How many points the trajectories this plugin passes on have, for inputs of
        ``n_points`` (the run's memory estimate, :meth:`lfdkit.Pipeline.validate`): the same
        by default; a stage that resamples says so."""
        return n_points

    def draw_figures(self, folder: Path, result: RunResult | None = None) -> list[Path]:
        """Figures of the plugin's own, drawn into ``folder`` (the run's ``figures/``) by the
        report when it draws figures (``report.figures``) after the run, with the run's
        ``result`` (its trajectories, the frame the other figures use): the robot's
        execution, the GAN's training losses. Returns the files written; none by default."""
        return []

    def set_output_dir(self, folder: Path) -> None:
        """The run's output dir, for a plugin that writes files of its own there (the GAN's
        training log and checkpoint). Called before fitting; the default writes nothing."""
        return None


_NAMES: dict[type, frozenset[str]] = {}


def _field_names(cls: type) -> frozenset[str]:
    if cls not in _NAMES:
        _NAMES[cls] = frozenset(f.name for f in dataclasses.fields(cls))
    return _NAMES[cls]
