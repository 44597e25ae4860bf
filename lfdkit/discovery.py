"""Finding plugins: built-ins, installed packages and the config's ``plugins:`` list.

Discovery is idempotent and runs at the start of every job (CLI run, multirun worker, Python
API), so every process sees the same registries. A plugin that fails to import is reported by
name with its error.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Iterable
from importlib.metadata import entry_points
from pathlib import Path

from lfdkit.errors import PluginError

#: Built-in plugin modules, imported explicitly so the list reads in one place. Each must be
#: light to import: torch, robosuite and mujoco are imported when a plugin is built or used.
BUILTIN_MODULES: tuple[str, ...] = (
    "lfdkit.datasets.handwriting",
    "lfdkit.datasets.lasa",
    "lfdkit.datasets.files",
    "lfdkit.filters.mad",
    "lfdkit.filters.svd_plane",
    "lfdkit.filters.resample",
    "lfdkit.filters.normalize",
    "lfdkit.representations.raw",
    "lfdkit.representations.bezier",
    "lfdkit.learners.mean",
    "lfdkit.learners.gan",
    "lfdkit.generalisers.none",
    "lfdkit.robots.none",
    "lfdkit.robots.kinematic",
    "lfdkit.robots.ur5e",
    "lfdkit.robots.auto",
    "lfdkit.metrics.trajectory",
    "lfdkit.learners.dmp",
    "lfdkit.learners.promp",
    "lfdkit.learners.gmr",
    "lfdkit.generalisers.affine",
    "lfdkit.generalisers.dmp",
    "lfdkit.generalisers.promp",
    "lfdkit.filters.noise",
)

ENTRY_POINT_GROUP = "lfdkit.plugins"

_loaded: set[str] = set()


def _import_module(name: str, what: str) -> None:
    try:
        importlib.import_module(name)
    except PluginError:
        raise
    except Exception as err:
        raise PluginError(f"{what} '{name}' failed to import: {type(err).__name__}: {err}") from err


def _import_file(path: Path) -> None:
    """Import a plugin file under a stable module name derived from its absolute path."""
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    module_name = f"lfdkit_user_plugins.{path.stem}_{digest}"
    if module_name in sys.modules:
        return
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise PluginError(f"plugin file '{path}' cannot be imported (not a Python file?)")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as err:
        del sys.modules[module_name]
        raise PluginError(
            f"plugin file '{path}' failed to import: {type(err).__name__}: {err}"
        ) from err


def resolve_plugin_path(entry: str, search_dirs: Iterable[Path]) -> Path | None:
    """A ``plugins:`` entry that names a ``.py`` file, resolved against ``search_dirs``."""
    if not entry.endswith(".py"):
        return None
    candidate = Path(entry).expanduser()
    if candidate.is_absolute():
        return candidate
    for base in search_dirs:
        if (base / candidate).is_file():
            return (base / candidate).resolve()
    return candidate.resolve()


def load_plugins(extra: Iterable[str] = (), search_dirs: Iterable[Path] = ()) -> None:
    """Import built-ins, ``lfdkit.plugins`` entry points and ``extra`` (modules or .py files).

    Args:
        extra: module names (``my_lab.lfd_plugins``) or paths to ``.py`` files; relative paths
            are looked up in ``search_dirs`` (the working directory and the project root).
    """
    for name in BUILTIN_MODULES:
        if name not in _loaded:
            _import_module(name, "built-in plugin module")
            _loaded.add(name)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        key = f"entry-point:{ep.name}={ep.value}"
        if key in _loaded:
            continue
        try:
            ep.load()
        except Exception as err:
            raise PluginError(
                f"plugin entry point '{ep.name}' ({ep.value}) failed to load: "
                f"{type(err).__name__}: {err}"
            ) from err
        _loaded.add(key)
    dirs = [Path.cwd(), *search_dirs]
    for entry in extra:
        entry = str(entry)
        path = resolve_plugin_path(entry, dirs)
        if path is None:
            _import_module(entry, "plugin module")
            continue
        if not path.is_file():
            raise PluginError(
                f"plugin file '{entry}' not found (looked in {[str(d) for d in dirs]}); "
                "give an absolute path or one relative to the working directory"
            )
        _import_file(path)
