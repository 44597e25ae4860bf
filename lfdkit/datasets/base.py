"""Dataset interface: where demonstrations come from."""

from __future__ import annotations

from abc import ABC, abstractmethod

from lfdkit.types import DemoSet


class Dataset(ABC):
    """Loads a :class:`~lfdkit.types.DemoSet` in the dataset's own units."""

    registry_name: str = ""

    @abstractmethod
    def load(self) -> DemoSet:
        """Read or generate the demonstrations."""
