from __future__ import annotations

from pathlib import Path

import pytest
from conftest import ROOT

from lfdkit.errors import ConfigError, PluginError
from lfdkit.registry import FILTERS, LEARNERS, Registry


class Base:
    pass


def test_register_build_and_check_params() -> None:
    reg: Registry[Base] = Registry("widget", "widget")

    @reg.register("knob")
    class Knob(Base):
        def __init__(self, size: float = 1.0, mode: str = "a", items: list[int] | None = None):
            self.size, self.mode, self.items = size, mode, items

    built = reg.build("knob", {"size": 2, "items": [1, 2]})
    assert isinstance(built, Knob) and built.size == 2.0 and isinstance(built.size, float)
    assert reg.names() == ["knob"] and "knob" in reg

    with pytest.raises(
        ConfigError, match=r"widget 'knob': parameter 'size' = 'big' should be float"
    ):
        reg.build("knob", {"size": "big"})
    with pytest.raises(ConfigError, match=r"no parameter 'sise'.*Did you mean 'size'"):
        reg.build("knob", {"sise": 2.0})
    with pytest.raises(ConfigError, match="should be"):
        reg.build("knob", {"items": ["x"]})


def test_duplicate_name_names_first_definition() -> None:
    reg: Registry[Base] = Registry("widget", "widget")

    @reg.register("knob")
    class Knob(Base):
        pass

    with pytest.raises(PluginError) as err:

        @reg.register("knob")
        class OtherKnob(Base):
            pass

    message = str(err.value)
    assert "already registered" in message and "test_registry.py:" in message
    assert "Knob" in message and "OtherKnob" in message


def test_unknown_name_lists_available_and_closest() -> None:
    with pytest.raises(PluginError) as err:
        FILTERS.get("madd")
    message = str(err.value)
    assert "unknown filter 'madd'" in message
    assert "Did you mean 'mad'" in message
    for name in ("mad", "svd_plane", "resample", "normalize"):
        assert name in message
    assert "register" in message


def test_missing_required_parameter() -> None:
    reg: Registry[Base] = Registry("widget", "widget")

    @reg.register("needs")
    class Needs(Base):
        def __init__(self, path: str):
            self.path = path

    with pytest.raises(ConfigError, match=r"needs parameter\(s\) \['path'\]"):
        reg.build("needs", {})


def test_builtin_names() -> None:
    assert "mean" in LEARNERS


def _imports(module_file: Path) -> set[str]:
    """Every module a file imports, at its top or inside a function."""
    import ast

    found: set[str] = set()
    for node in ast.walk(ast.parse(module_file.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found |= {node.module, *(f"{node.module}.{a.name}" for a in node.names)}
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
    return found


@pytest.mark.parametrize(
    "lower,upper",
    [("lfdkit/schema.py", "lfdkit.registry"), ("lfdkit/experiments", "lfdkit.cli")],
)
def test_no_import_cycle_between_layers(lower: str, upper: str) -> None:
    """The schema is below the registry and the multirun machinery below the CLI: neither
    imports the layer above it, even inside a function (shared helpers live in lfdkit.names
    and lfdkit.console)."""
    path = ROOT / lower
    files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
    for file in files:
        assert not {m for m in _imports(file) if m == upper or m.startswith(upper + ".")}, file
