"""One dataclass config per plugin: defaults, types, ranges and a one-line doc per field.

A plugin declares its parameters once, as a frozen dataclass derived from :class:`Config`, and
registers it with the plugin::

    from lfdkit.schema import Config, param

    @dataclass(frozen=True)
    class SavgolConfig(Config):
        window: int = param(11, "odd window length, in samples", ge=3)
        order: int = param(3, "polynomial order", ge=0)

    @FILTERS.register("savgol", SavgolConfig)
    class SavgolFilter(Filter):
        config: SavgolConfig

        def transform(self, demos): ... self.config.window ...

Everything else is read from it: ``SavgolFilter(window=21)`` and ``FILTERS.build("savgol",
{"window": 21})`` check the keys, types and ranges before the plugin sees them (a typo or a bad
value names the key, the plugin and what was expected); ``conf/preprocess/...`` must list the
same defaults (a test holds every YAML to its dataclass); ``lfdkit plugins savgol`` prints the
table of fields. Checks that involve several fields (``window`` odd and below the length) belong
in the config's ``check()``.

Every value is also held to what numpy and torch can take, whatever the plugin: numbers (also
inside lists) must be finite, integers must fit in 64 bits, and a ``seed`` (or ``*_seed``) must
lie in ``[0, 2**32 - 1]``. A plugin that computes in float32 (the GAN, in torch) says so
(``precision = "float32"`` on its class): its float parameters must then lie within float32's
range, with room for the factors the computation multiplies them by (:data:`MARGIN`), since
``learner.lr=1e300`` passes every float64 check and overflows in the first optimiser step.
"""

from __future__ import annotations

import collections.abc as cabc
import dataclasses
import inspect
import math
import types
import typing
from collections.abc import Mapping
from typing import Any, ClassVar

from lfdkit.errors import ConfigError

#: The largest integer numpy's default integers (int64) hold.
MAX_INT = 2**63 - 1
#: The largest seed every random generator lfdkit uses accepts (numpy's legacy ``seed``).
MAX_SEED = 2**32 - 1
_BOUNDS = ("ge", "gt", "le", "lt")
#: The largest and the smallest positive normal float32, and the room kept inside them: a
#: float32 parameter is multiplied by small factors before it is used (Adam takes 10 lr at
#: its first step), so it must lie within ``[TINY * MARGIN, LARGEST / MARGIN]`` (or be 0).
FLOAT32_LARGEST, FLOAT32_TINY, MARGIN = 3.4028234663852886e38, 1.1754943508222875e-38, 1e3


def precision_problem(value: Any, precision: str) -> str | None:
    """Why the float ``value`` (or a float in the list ``value``) cannot be computed with in
    ``precision`` (``"float64"`` or ``"float32"``); ``None``: it can."""
    if precision != "float32":
        return None
    if isinstance(value, (list, tuple)):
        return next(filter(None, (precision_problem(v, precision) for v in value)), None)
    if not isinstance(value, float) or value == 0.0:
        return None
    low, high = FLOAT32_TINY * MARGIN, FLOAT32_LARGEST / MARGIN
    if low <= abs(value) <= high:
        return None
    return (
        f"is beyond what float32 (the precision it is computed in) holds with room to compute: "
        f"give 0 or a magnitude in [{low:.3g}, {high:.3g}]"
    )


def param(
    default: Any = dataclasses.MISSING,
    doc: str = "",
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    each: bool = False,
    expected: str = "",
    resumable: bool = False,
) -> Any:
    """A config field: its default, a one-line doc, and the range its value (or, with
    ``each``, every element of its list) must lie in (``None`` is always allowed where the
    type admits it); ``expected`` words the range for messages when the bounds alone would
    not (``"'gcv' or a number >= 0"``). ``resumable``: the field may differ between an
    interrupted training and the run that resumes it (:func:`resumable_fields`). Lists and
    tuples as defaults are stored as tuples."""
    if isinstance(default, list):
        default = tuple(default)
    metadata: dict[str, Any] = {
        "doc": doc,
        "each": each,
        "expected": expected,
        "resumable": resumable,
    }
    metadata.update({k: v for k, v in zip(_BOUNDS, (ge, gt, le, lt), strict=True) if v is not None})
    return dataclasses.field(default=default, metadata=metadata)


def resumable_fields(config: type) -> tuple[str, ...]:
    """The fields of a config dataclass marked ``param(..., resumable=True)``, in order."""
    return tuple(f.name for f in dataclasses.fields(config) if f.metadata.get("resumable", False))


def range_text(meta: Mapping[str, Any]) -> str:
    """``>= 1``, ``in [0, 1)``, ``> 0``... for a field's bounds ('' when it has none)."""
    low = ("[", meta["ge"]) if "ge" in meta else ("(", meta["gt"]) if "gt" in meta else None
    high = ("]", meta["le"]) if "le" in meta else (")", meta["lt"]) if "lt" in meta else None
    if low and high:
        return f"in {low[0]}{low[1]:g}, {high[1]:g}{high[0]}"
    if low:
        return f"{'>=' if low[0] == '[' else '>'} {low[1]:g}"
    if high:
        return f"{'<=' if high[0] == ']' else '<'} {high[1]:g}"
    return ""


def _in_range(value: Any, meta: Mapping[str, Any]) -> bool:
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return True
    return (
        ("ge" not in meta or value >= meta["ge"])
        and ("gt" not in meta or value > meta["gt"])
        and ("le" not in meta or value <= meta["le"])
        and ("lt" not in meta or value < meta["lt"])
    )


def type_name(annotation: Any) -> str:
    """What a type hint asks for, in words: ``one of ['time', 'arc_length']``, ``float or None``."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is typing.Literal:
        return f"one of {list(args)}"
    if origin in (typing.Union, types.UnionType):
        return " or ".join(type_name(arg) for arg in args)
    if origin in (list, tuple, cabc.Sequence):
        return f"a list of {type_name(args[0])}" if args else "a list"
    if annotation is type(None):
        return "None"
    return getattr(annotation, "__name__", None) or str(annotation).replace("typing.", "")


def matches(value: Any, annotation: Any) -> bool:
    """Whether a config value (YAML scalars, lists, mappings) is of the type a field declares."""
    if annotation is inspect.Parameter.empty or annotation is Any:
        return True
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        return any(matches(value, arg) for arg in typing.get_args(annotation))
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
        return not args or all(matches(v, args[0]) for v in value)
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


def _widen(value: Any, annotation: Any) -> Any:
    """An int given where the field is a float (YAML ``1`` for ``1.0``) becomes a float; a
    list becomes a tuple, so that a frozen config holds no mutable value."""
    if annotation is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        if float in args and int not in args:
            return _widen(value, float)
        for arg in args:
            if typing.get_origin(arg) in (list, tuple, cabc.Sequence) and isinstance(
                value, (list, tuple)
            ):
                return _widen(value, arg)
    if isinstance(value, (list, tuple)):
        args = typing.get_args(annotation)
        inner = args[0] if args and origin in (list, tuple, cabc.Sequence) else Any
        return tuple(_widen(v, inner) for v in value)
    return value


@dataclasses.dataclass(frozen=True)
class Config:
    """Base of every plugin's config: checks each field in ``__post_init__``.

    ``owner`` (``"filter 'mad'"``) is what error messages call the plugin; the registry sets it
    when the config is registered with one.
    """

    owner: ClassVar[str] = ""
    #: The prefix of the parameters' keys in the run config (``"dataset."``), for messages;
    #: the registry sets it.
    key_prefix: ClassVar[str] = ""
    #: The floating-point type the plugin computes in (the registry copies the plugin
    #: class's ``precision``); float parameters must lie in its range (:func:`precision_problem`).
    precision: ClassVar[str] = "float64"

    def __post_init__(self) -> None:
        hints = field_types(type(self))
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            annotation = hints.get(f.name, Any)
            if not matches(value, annotation):
                raise ConfigError(
                    f"{self._owner()}: parameter '{f.name}' = {_plain(value)!r} should be "
                    f"{type_name(annotation)}"
                )
            problem = value_problem(f.name, value)
            if problem:
                raise ConfigError(
                    f"{self._owner()}: parameter '{f.name}' = {_plain(value)!r} {problem}"
                )
            values = (
                value if f.metadata.get("each") and isinstance(value, (list, tuple)) else (value,)
            )
            if not all(_in_range(v, f.metadata) for v in values):
                what = f.metadata.get("expected") or range_text(f.metadata)
                verb = "have every element" if f.metadata.get("each") else "be"
                raise ConfigError(
                    f"{self._owner()}: {f.name} must {verb} {what}, got {_plain(value)!r}"
                )
            value = _widen(value, annotation)
            problem = precision_problem(value, self.precision)
            if problem:
                raise ConfigError(
                    f"{self._owner()}: parameter '{f.name}' = {_plain(value)!r} {problem}"
                )
            object.__setattr__(self, f.name, value)
        self.check()

    def check(self) -> None:
        """Checks that involve several fields; raise :class:`ConfigError` (override)."""

    def fail(self, message: str) -> typing.NoReturn:
        """Raise :class:`ConfigError` with ``message`` prefixed by the plugin's name."""
        raise ConfigError(f"{self._owner()}: {message}")

    @classmethod
    def _owner(cls) -> str:
        return cls.owner or cls.__name__

    @classmethod
    def from_params(cls, params: Mapping[str, Any], owner: str = "") -> Config:
        """The config for ``params`` (a config node's keys): unknown and missing keys are
        :class:`ConfigError` naming them (with the closest known key) and ``owner``, the
        plugin (default: the one the config is registered with)."""
        from lfdkit.names import did_you_mean

        owner = owner or cls._owner()

        names = {f.name for f in dataclasses.fields(cls) if f.init}
        for key in params:
            if key not in names:
                raise ConfigError(
                    f"{owner} has no parameter '{key}'.{did_you_mean(key, names)} "
                    f"Its parameters: {sorted(names)}"
                )
        required = [
            f.name
            for f in dataclasses.fields(cls)
            if f.init
            and f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING
            and f.name not in params
        ]
        if required:
            where = ", ".join(f"{cls.key_prefix}{key}=..." for key in required)
            raise ConfigError(
                f"{owner} needs parameter(s) {required}; set them in the config ({where})"
            )
        return cls(**params)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (tuples as lists, as in the YAML and in checkpoints)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}


def _plain(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


_TYPES: dict[type, dict[str, Any]] = {}


def field_types(cls: type) -> dict[str, Any]:
    """The resolved type hints of a config dataclass's fields (cached per class)."""
    if cls not in _TYPES:
        try:
            _TYPES[cls] = typing.get_type_hints(cls)
        except Exception:  # an unresolvable forward reference: no type checks
            _TYPES[cls] = {}
    return _TYPES[cls]


def defaults(cls: type[Config]) -> dict[str, Any]:
    """Each field's default (lists for tuples, as in the YAML), or ``dataclasses.MISSING``."""
    return {f.name: _plain(f.default) for f in dataclasses.fields(cls)}


def describe(cls: type[Config]) -> list[tuple[str, str, str, str]]:
    """``(name, type, default, doc with range)`` per field, for ``lfdkit plugins NAME``."""
    hints = field_types(cls)
    rows = []
    for f in dataclasses.fields(cls):
        default = "(required)" if f.default is dataclasses.MISSING else repr(_plain(f.default))
        bounds = range_text(f.metadata)
        doc = f.metadata.get("doc", "")
        if bounds:
            doc = f"{doc} ({'each ' if f.metadata.get('each') else ''}{bounds})".strip()
        rows.append((f.name, type_name(hints.get(f.name, Any)), default, doc))
    return rows


def from_signature(cls: type, owner: str) -> type[Config]:
    """A config dataclass made from the constructor of a plugin that declares none (a plugin
    written as ``def __init__(self, window: int = 11)``): its parameters, defaults and type
    hints become the fields, so its values are checked as any other plugin's."""
    init = cls.__init__  # type: ignore[misc]
    try:
        hints = typing.get_type_hints(init)
    except Exception:
        hints = {}
    fields: list[Any] = []
    for key, p in inspect.signature(init).parameters.items():
        if key == "self" or p.kind not in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY):
            continue
        annotation = hints.get(key, Any)
        if p.default is inspect.Parameter.empty:
            fields.append((key, annotation))
        else:
            fields.append((key, annotation, dataclasses.field(default=p.default)))
    # fields with defaults may precede required ones in a signature of keyword-only params
    made = dataclasses.make_dataclass(
        f"{cls.__name__}Config", fields, bases=(Config,), frozen=True, kw_only=True
    )
    made.owner = owner  # type: ignore[attr-defined]
    _TYPES[made] = {f[0]: f[1] for f in fields}
    return made
