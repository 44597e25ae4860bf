"""What every registered plugin has, whatever its interface.

Each interface (``Dataset``, ``Filter``, ``Representation``, ``Learner``, ``Generaliser``,
``Robot``) derives from :class:`Plugin`, so the pipeline calls the optional hooks below on any
plugin without looking them up; a plugin overrides those it needs.
"""

from __future__ import annotations

from pathlib import Path


class Plugin:
    """A registered implementation of one of lfdkit's interfaces.

    Attributes:
        registry_name: the name it was registered under (set by ``Registry.register``).
    """

    registry_name: str = ""

    def set_output_dir(self, folder: Path) -> None:
        """The run's output dir, for a plugin that writes files of its own there (the GAN's
        training log and checkpoint). Called before fitting; the default writes nothing."""
        return None
