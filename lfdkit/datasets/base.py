"""Dataset interface: where demonstrations come from."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

from lfdkit.plugin import Plugin
from lfdkit.types import DemoSet


def shape_names(shape: object) -> list[str]:
    """A dataset's ``shape`` parameter (one name, or a list of them) as a list of names, one
    per class."""
    return [str(s) for s in (shape if isinstance(shape, (list, tuple)) else [shape])]


class Dataset(Plugin, ABC):
    """Loads a :class:`~lfdkit.types.DemoSet` in the dataset's own units."""

    @abstractmethod
    def load(self) -> DemoSet:
        """Read or generate the demonstrations."""

    def report(self) -> dict[str, Any]:
        """What the last :meth:`load` read, for ``metrics.json`` under ``dataset`` (files
        loaded, files skipped and why); empty by default."""
        return {}
