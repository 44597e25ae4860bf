"""Metric interface: compare a candidate trajectory with a reference."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class Metric(ABC):
    """A scalar score of ``candidate`` against ``reference`` (both ``(n, n_dims)``)."""

    registry_name: str = ""
    #: True when the metric only looks at the candidate (jerk).
    candidate_only: bool = False
    #: The score's unit, ``{u}`` standing for the data's (``"{u}^2"``; ``""``: none).
    unit: str = "{u}"

    def unit_of(self, units: str) -> str:
        """The score's unit for data in ``units`` (``mm^2``; ``""`` for a ratio)."""
        return self.unit.format(u=units or "unit")

    @abstractmethod
    def __call__(self, candidate: np.ndarray, reference: np.ndarray) -> float: ...

    def peak_bytes(self, n_candidate: int, n_reference: int) -> float:
        """Memory the metric takes at its peak for trajectories of these lengths (the run
        checks it before anything trains); the default: nothing beyond its inputs."""
        return 0.0
