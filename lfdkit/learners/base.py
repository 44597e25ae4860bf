"""Learner interface: learn from demonstrations, generate trajectories.

Channels (orientations, gripper, joints: :mod:`lfdkit.channels`) are handled here, once for
every learner: :meth:`Learner.fit` of a set that carries them gives the learner's own ``fit``
the positions with the channels stacked as extra columns (:class:`ChannelLayout`), and
``generate`` splits what it made back into positions and channels (unit quaternions, gripper in
``[0, 1]``); ``sample`` returns the positions. A checkpoint keeps the layout in
``channels.npz``. A learner's code therefore only ever sees positions of some number of columns.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.archive import read_npz
from lfdkit.atomic import atomic_path
from lfdkit.channels import ChannelLayout
from lfdkit.checkpoints import RETRAIN
from lfdkit.errors import ConfigError, DataError
from lfdkit.plugin import Plugin
from lfdkit.schema import Config, param
from lfdkit.types import Demonstration, DemoSet


@dataclass(frozen=True)
class LearnerConfig(Config):
    """What every built-in learner takes, so that one override holds for a sweep over
    learners (``lfdkit -m experiment=table1 learner.progress=false``)."""

    progress: bool = param(
        True,
        "show a progress bar while fitting (the GAN's epochs, a per-class learner's classes), "
        "on a terminal once fitting has taken 2 s",
        resumable=True,
    )


class Learner(Plugin, ABC):
    """Learns one or several motion classes (labels) in the preprocessed space.

    ``fit`` sees the training set produced by the representation; ``generate`` returns a
    trajectory of the same space and dimensionality (the pipeline maps it back to dataset units).
    ``save``/``load`` write and read a checkpoint folder that holds all that ``generate`` needs.
    """

    #: Whether :meth:`resume_from` can continue an interrupted training (the GAN's).
    resumable: bool = False
    #: How the fitted set's channels were stacked (``None``: positions only).
    channel_layout: ChannelLayout | None = None
    #: Depth of the learner's own calls inside a channel-handling wrapper (a subclass calling
    #: ``super().fit``): only the outermost stacks and splits.
    _channel_calls: int = 0

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Wraps the subclass's own ``fit``, ``generate``, ``sample``, ``save`` and ``load``
        with the channel handling of the module docstring."""
        super().__init_subclass__(**kwargs)
        for name, wrap in WRAPPERS.items():
            own = cls.__dict__.get(name)
            if own is None:
                continue
            if isinstance(own, classmethod):
                wrapped: Any = classmethod(wrap(own.__func__))
            else:
                wrapped = wrap(own)
            setattr(cls, name, wrapped)

    @abstractmethod
    def fit(self, demos: DemoSet) -> Learner:
        """Learn from the training demonstrations."""

    @abstractmethod
    def generate(self, label: str | None = None, n_points: int | None = None) -> Demonstration:
        """One trajectory of class ``label`` (``None``: the only or first class learnt)."""

    def sample(
        self, label: str | None = None, n: int = 1, n_points: int | None = None, seed: int = 0
    ) -> np.ndarray:
        """``n`` trajectories ``(n, n_points, n_dims)`` of class ``label`` drawn from what the
        learner learnt (the same ``seed``, the same draws). Learners with a distribution over
        trajectories (the GAN with latent noise, ProMP) draw distinct ones; the default, for
        deterministic learners, repeats :meth:`generate`."""
        if n < 1:
            raise DataError(f"learner '{self.registry_name}': sample needs n >= 1, got {n}")
        positions = self.generate(label, n_points).positions
        return np.repeat(positions[None], n, axis=0)

    @property
    def draws_samples(self) -> bool:
        """Whether :meth:`sample` draws distinct trajectories (a distribution was learnt), not
        :meth:`generate` repeated. The report then shows a few of them."""
        return False

    @property
    def params(self) -> dict[str, Any]:
        """The parameters as a plain dict (the config's fields): what a checkpoint records and
        a resumed or loaded run is compared with."""
        return self.config.to_dict()

    @property
    @abstractmethod
    def labels(self) -> list[str | None]:
        """The classes this learner can generate."""

    @abstractmethod
    def save(self, path: Path) -> None:
        """Write a checkpoint into the folder ``path`` (created if missing)."""

    @classmethod
    @abstractmethod
    def load(cls, path: Path) -> Learner:
        """Read a checkpoint written by :meth:`save`."""

    def resolve_label(self, label: str | None) -> str | None:
        """``label`` if this learner learnt it (``None``: the first class learnt).

        Raises:
            DataError: the learner has not been fitted or loaded.
            ConfigError: ``label`` was not learnt; the message lists the classes that were.
        """
        labels = self.labels
        if not labels:
            raise DataError(
                f"learner '{self.registry_name}' has not been fitted; call fit or load a checkpoint"
            )
        if label is None:
            return labels[0]
        if label not in labels:
            raise ConfigError(
                f"learner '{self.registry_name}' has not learnt label {label!r}; labels learnt: "
                f"{labels}"
            )
        return label

    def resume_from(self, path: Path | str) -> None:
        """Make the next :meth:`fit` continue an interrupted training from ``path`` (a run dir
        or a training checkpoint). Only learners that train in steps can; the default says so.
        """
        raise ConfigError(
            f"learner '{self.registry_name}' fits in one step and cannot resume; drop "
            "checkpoint.resume"
        )

    def check_compatible(self, params: dict[str, Any], path: Path) -> None:
        """Raise :class:`~lfdkit.errors.CheckpointError` if this learner, loaded from ``path``,
        is not what ``params`` (the run config's learner node) describe, e.g. other network
        sizes. The default checks nothing."""
        return None

    def report(self) -> dict[str, Any]:
        """Scalars for ``metrics.json`` under ``learner`` (training time, epochs, ...)."""
        return {}


CHANNELS_FILE = "channels.npz"


def _outermost(method: Callable[..., Any], self: Learner, *args: Any, **kwargs: Any) -> Any:
    """``method`` called with the wrapper depth raised: calls inside it pass through."""
    self._channel_calls += 1
    try:
        return method(self, *args, **kwargs)
    finally:
        self._channel_calls -= 1


def _fit(method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def fit(self: Learner, demos: DemoSet, *args: Any, **kwargs: Any) -> Any:
        if self._channel_calls:
            return method(self, demos, *args, **kwargs)
        layout = ChannelLayout.of(demos)
        self.channel_layout = layout
        stacked = demos if layout is None else layout.stack_set(demos)
        return _outermost(method, self, stacked, *args, **kwargs)

    return fit


def _generate(method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def generate(self: Learner, *args: Any, **kwargs: Any) -> Any:
        layout = self.channel_layout
        if layout is None or self._channel_calls:
            return method(self, *args, **kwargs)
        return layout.split(_outermost(method, self, *args, **kwargs))

    return generate


def _sample(method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def sample(self: Learner, *args: Any, **kwargs: Any) -> Any:
        layout = self.channel_layout
        if layout is None or self._channel_calls:
            return method(self, *args, **kwargs)
        return _outermost(method, self, *args, **kwargs)[..., : layout.n_dims]

    return sample


def _save(method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def save(self: Learner, path: Path, *args: Any, **kwargs: Any) -> Any:
        if self._channel_calls:
            return method(self, path, *args, **kwargs)
        result = _outermost(method, self, path, *args, **kwargs)
        channels = Path(path) / CHANNELS_FILE
        if self.channel_layout is not None:
            with atomic_path(channels) as tmp:
                np.savez(tmp, **self.channel_layout.arrays())
        elif channels.is_file():
            channels.unlink()
        return result

    return save


def _load(method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def load(cls: type[Learner], path: Path, *args: Any, **kwargs: Any) -> Any:
        learner = method(cls, path, *args, **kwargs)
        channels = Path(path) / CHANNELS_FILE
        if isinstance(learner, Learner) and channels.is_file():
            arrays = read_npz(channels, "channel layout", "the checkpoint is incomplete", RETRAIN)
            learner.channel_layout = ChannelLayout.from_arrays(arrays, str(channels))
        return learner

    return load


#: The channel handling of each wrapped method (:meth:`Learner.__init_subclass__`).
WRAPPERS: dict[str, Callable[[Callable[..., Any]], Callable[..., Any]]] = {
    "fit": _fit,
    "generate": _generate,
    "sample": _sample,
    "save": _save,
    "load": _load,
}
