"""The ``none`` generaliser: no generalisation stage."""

from __future__ import annotations

from lfdkit.generalisers.base import Generaliser
from lfdkit.registry import GENERALISERS
from lfdkit.task import Task
from lfdkit.types import Demonstration, DemoSet


@GENERALISERS.register("none")
class NoGeneraliser(Generaliser):
    """Skips the stage: the pipeline reports no ``generalisation`` metrics."""

    active = False

    def adapt(
        self, trajectory: Demonstration, task: Task, demos: DemoSet | None = None
    ) -> Demonstration:
        return trajectory
