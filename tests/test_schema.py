"""The per-plugin config dataclasses (lfdkit/schema.py): one place for defaults, types, ranges
and docs, checked wherever a plugin is built."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pytest

from lfdkit.errors import ConfigError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS, Registry
from lfdkit.schema import Config, describe, param
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class WidgetConfig(Config):
    width: int = param(3, "odd width, in samples", ge=1)
    gain: float = param(0.5, "gain", gt=0, lt=1)
    sizes: list[int] = param((16, 16), "two sizes", ge=16, each=True)
    mode: str | None = param(None, "a mode, or null")

    def check(self) -> None:
        if self.width % 2 == 0:
            self.fail(f"width must be odd, got {self.width}")


def widget_registry() -> tuple[Registry[Filter], type[Filter]]:
    registry: Registry[Filter] = Registry("widget", "widget")

    @registry.register("w", WidgetConfig)
    class Widget(Filter):
        config: WidgetConfig

        def transform(self, demos: DemoSet) -> DemoSet:
            return demos

    return registry, Widget


def test_a_config_checks_types_ranges_and_its_own_rules() -> None:
    registry, _ = widget_registry()
    assert WidgetConfig().to_dict() == {"width": 3, "gain": 0.5, "sizes": [16, 16], "mode": None}
    cases = {
        "width": (0, "widget 'w': width must be >= 1, got 0"),
        "gain": (1.0, "gain must be in (0, 1), got 1.0"),
        "sizes": ([16, 8], "sizes must have every element >= 16, got [16, 8]"),
        "mode": (3, "parameter 'mode' = 3 should be str or None"),
    }
    for key, (value, message) in cases.items():
        with pytest.raises(ConfigError) as caught:
            registry.build("w", {key: value})
        assert message in str(caught.value), key
    with pytest.raises(ConfigError, match="widget 'w': width must be odd, got 4"):
        WidgetConfig(width=4)
    with pytest.raises(ConfigError, match="has no parameter 'widht'. Did you mean 'width'"):
        registry.build("w", {"widht": 5})
    with pytest.raises(ConfigError, match="not a finite number"):
        registry.build("w", {"gain": float("nan")})


def test_a_plugin_takes_its_config_params_or_positional_values() -> None:
    registry, widget = widget_registry()
    built = registry.build("w", {"width": 5, "mode": "fast"})
    assert built.config == WidgetConfig(width=5, mode="fast")
    assert widget(WidgetConfig(width=7)).config.width == 7
    assert widget(9).config.width == 9 and widget(width=9).width == 9  # attribute view
    assert widget(sizes=[20, 30]).config.sizes == (20, 30)  # lists held as tuples
    with pytest.raises(dataclasses.FrozenInstanceError):
        built.config.width = 1  # type: ignore[misc]
    with pytest.raises(TypeError, match="two values for 'width'"):
        widget(5, width=5)
    with pytest.raises(AttributeError):
        _ = built.no_such_field
    with pytest.raises(AttributeError, match=r"frozen config.*\.replace\(width=\.\.\.\)"):
        built.width = 7  # a parameter is not set as an attribute: replace() makes a new plugin
    replaced = built.replace(width=7)
    assert replaced.config == WidgetConfig(width=7, mode="fast") and type(replaced) is widget
    assert built.config == WidgetConfig(width=5, mode="fast")  # left as it is
    with pytest.raises(ConfigError, match="width must be odd"):
        replaced.replace(width=8)
    assert replaced.config.width == 7


def test_describe_lists_each_field_with_type_default_and_range() -> None:
    rows = {name: (kind, default, doc) for name, kind, default, doc in describe(WidgetConfig)}
    assert rows["width"] == ("int", "3", "odd width, in samples (>= 1)")
    assert rows["gain"][2] == "gain (in (0, 1))"
    assert rows["sizes"] == ("a list of int", "[16, 16]", "two sizes (each >= 16)")


def test_every_built_in_plugin_declares_its_config() -> None:
    from lfdkit.registry import ALL

    for kind, registry in ALL.items():
        if kind == "metric":  # metrics take no parameters
            continue
        for name in registry.names():
            cls = registry.get(name)
            if not cls.__module__.startswith("lfdkit."):  # a test's or the user's own plugin
                continue
            assert not cls.signature_config, f"{kind} '{name}'"
            assert issubclass(cls.Config, Config) and dataclasses.is_dataclass(cls.Config)
    assert FILTERS.get("mad").Config.owner == "filter 'mad'"
