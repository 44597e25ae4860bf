"""Finding plugins: built-ins, installed packages and the config's ``plugins:`` list.

Trust model: a config is code. Its ``plugins:`` entries are imported, and importing runs
them, so lfdkit imports only what the config being run names: relative paths from the working
directory alone, shipped plugins by ``lfdkit:plugins/NAME.py``, never a file found by
searching. A run dir's config is someone else's code: :meth:`lfdkit.Pipeline.from_run_dir`
imports its plugins only when asked to (``trust_plugins=True``).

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
    "lfdkit.filters.quat_outliers",
    "lfdkit.metrics.channels",
)

ENTRY_POINT_GROUP = "lfdkit.plugins"
#: A ``plugins:`` entry ``lfdkit:plugins/NAME.py`` names a file shipped in lfdkit's plugins/.
SHIPPED_PREFIX = "lfdkit:"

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


def shipped_plugin(entry: str) -> Path | None:
    """The file a ``plugins:`` entry ``lfdkit:plugins/NAME.py`` names inside the project's
    ``plugins/`` folder (``None`` for other entries); :class:`PluginError` for one that
    points outside it."""
    if not entry.startswith(SHIPPED_PREFIX):
        return None
    from lfdkit.config import project_root

    folder = (project_root() / "plugins").resolve()
    path = (project_root() / entry[len(SHIPPED_PREFIX) :]).resolve()
    if path.parent != folder or path.suffix != ".py":
        raise PluginError(
            f"plugin entry '{entry}' must name a .py file in lfdkit's own plugins/ folder "
            f"({folder}), e.g. {SHIPPED_PREFIX}plugins/savgol.py"
        )
    return path


def resolve_plugin_path(entry: str) -> Path | None:
    """The ``.py`` file a ``plugins:`` entry names (``None``: it names a module). A relative
    path is relative to the working directory, and only to it: no other folder is searched,
    so no file the user did not point at is run. ``lfdkit:plugins/NAME.py`` is a file shipped
    in the project's ``plugins/`` folder, wherever lfdkit runs."""
    path = shipped_plugin(entry)
    if path is not None:
        return path
    if not entry.endswith(".py"):
        return None
    candidate = Path(entry).expanduser()
    return candidate if candidate.is_absolute() else (Path.cwd() / candidate).resolve()


def untrusted(entries: Iterable[str]) -> list[str]:
    """The ``plugins:`` entries that are not shipped with lfdkit (files or modules of
    someone's choosing: importing them runs their code)."""
    return [str(entry) for entry in entries if shipped_plugin(str(entry)) is None]


def load_plugins(extra: Iterable[str] = ()) -> None:
    """Import built-ins, ``lfdkit.plugins`` entry points and ``extra`` (modules or .py files).

    Args:
        extra: module names (``my_lab.lfd_plugins``), paths to ``.py`` files (relative ones
            from the working directory) or ``lfdkit:plugins/NAME.py`` (a file shipped with
            lfdkit); see :func:`resolve_plugin_path`.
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
    for entry in extra:
        entry = str(entry)
        path = resolve_plugin_path(entry)
        if path is None:
            _import_module(entry, "plugin module")
            continue
        if not path.is_file():
            raise PluginError(
                f"plugin file '{entry}' not found ({path}); give an absolute path, one "
                f"relative to the working directory ({Path.cwd()}), or {SHIPPED_PREFIX}"
                "plugins/NAME.py for a plugin shipped with lfdkit"
            )
        _import_file(path)
