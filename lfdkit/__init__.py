"""lfdkit: learning from demonstration composed from plugins.

The pipeline is ``dataset -> filters -> representation -> learner -> generaliser -> robot ->
metrics -> report``; each arrow is an interface in a sub-package, each box a registered plugin.
Importing lfdkit is cheap: torch, robosuite and mujoco load only when a plugin that needs them is
built.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

__all__ = ["Pipeline", "RunResult", "compose", "load_plugins", "__version__"]


def __getattr__(name: str) -> Any:
    # Lazy so that `import lfdkit` stays fast and free of numpy/hydra until needed.
    if name in ("Pipeline", "RunResult"):
        from lfdkit import pipeline

        return getattr(pipeline, name)
    if name == "compose":
        from lfdkit.config import compose

        return compose
    if name == "load_plugins":
        from lfdkit.discovery import load_plugins

        return load_plugins
    raise AttributeError(f"module 'lfdkit' has no attribute {name!r}")
