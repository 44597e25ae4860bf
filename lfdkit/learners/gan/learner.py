"""The ``gan`` learner: a conditional MLP GAN trained with DILATE and jerk (paper section 3.3).

One model holds every class of its training set (a template library): ``generate(label)``
returns the trajectory of any learnt class. The learner resamples the demonstrations to its own
working resolution ``n_points`` and normalises them (one centre and one isotropic scale for all
classes, so DILATE's ``gamma`` means the same on any dataset); :meth:`generate` undoes both, so
trajectories come back in the space and at the length the learner was given.

Training writes a checkpoint (``checkpoint/last.pt`` in the run's output dir) every
``checkpoint_every`` epochs, when it ends, and when Ctrl-C or SIGTERM stops it; :meth:`resume_from`
continues from one (see :mod:`lfdkit.learners.gan.training`).

torch is imported when the learner is fitted or loaded, not when this module is imported.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import pickle
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO

import numpy as np

from lfdkit.atomic import atomic_path, own_folder, write_text
from lfdkit.errors import CheckpointError, ConfigError, DataError
from lfdkit.filters.resample import resample_demo
from lfdkit.interrupt import RunInterrupted, graceful_stop
from lfdkit.learners.base import Learner
from lfdkit.learners.gan import checkpoint_schema
from lfdkit.learners.gan.config import GanConfig
from lfdkit.reading import open_regular, read_json
from lfdkit.registry import LEARNERS
from lfdkit.rundir import TRAINING_CHECKPOINT
from lfdkit.schema import resumable_fields
from lfdkit.types import Demonstration, DemoSet, positions_usable

if TYPE_CHECKING:
    import torch

    from lfdkit.learners.gan.networks import Discriminator, Generator, NumpyGenerator

log = logging.getLogger(__name__)

WEIGHTS_FILE = "gan.pt"
META_FILE = "learner.json"
#: Training checkpoints of format 1 were written before the adversarial game was rebuilt (R1,
#: no latent-mean terms): they cannot be continued by today's loop.
CHECKPOINT_FORMAT = "lfdkit-gan-training/2"
#: Parameters that may differ between a checkpoint and the run that resumes it: the fields
#: marked ``param(..., resumable=True)`` in :class:`GanConfig` (lfdkit.resume reads the same).
RESUMABLE_CHANGES = resumable_fields(GanConfig)
#: What :meth:`GanLearner.generate` may return (the ``estimate`` parameter).
ESTIMATES = ("mean", "mode", "zero")
#: Parameters that fix the networks' shapes: a loaded learner must match them.
ARCHITECTURE = ("n_points", "latent_dim", "width", "depth")


@contextmanager
def _threads(n_threads: int) -> Iterator[None]:
    """torch and numba limited to ``n_threads`` CPU threads inside the block."""
    import numba
    import torch

    torch_before, numba_before = torch.get_num_threads(), numba.get_num_threads()
    torch.set_num_threads(n_threads)
    numba.set_num_threads(min(n_threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
    try:
        yield
    finally:
        torch.set_num_threads(torch_before)
        numba.set_num_threads(numba_before)


def read_torch(path: Path, what: str, remedy: str = "") -> Any:
    """The torch checkpoint ``path`` (``weights_only``: tensors and plain data only), opened
    as every file lfdkit reads (:func:`lfdkit.reading.open_regular`: a FIFO or a folder is
    refused, never waited on); :class:`CheckpointError` ``"cannot read <what> <path> (why)"``
    when it cannot be read."""
    import torch

    try:
        handle = open_regular(path)
    except OSError as err:
        raise CheckpointError(f"cannot read {what} {path} ({err.strerror or err}){remedy}") from err
    with handle:
        try:
            return torch.load(handle, map_location="cpu", weights_only=True)
        except Exception as err:  # the unpickler raises many kinds on damaged files
            raise CheckpointError(
                f"cannot read {what} {path} ({_unreadable(handle, err)}){remedy}"
            ) from err


def _unreadable(handle: BinaryIO, err: Exception) -> str:
    """Why torch could not read the file open at ``handle``, in words (not torch's advice to
    unpickle unknown files without ``weights_only``)."""
    handle.seek(0)
    start = handle.read(4)
    if not start:
        return "empty file"
    if start != b"PK\x03\x04":  # torch.save writes zip archives
        return "not a torch checkpoint"
    if isinstance(err, pickle.UnpicklingError) or "weights_only" in str(err):
        return "not an lfdkit checkpoint, or truncated"
    first_line = (str(err).strip().splitlines() or [type(err).__name__])[0]
    return f"truncated or damaged: {first_line[:120]}"


#: Epochs in which the discriminator should have separated real from generated (the
#: ``balance`` report's ``peak_clean_accuracy``).
EARLY_EPOCHS = 50


def balance_report(history: list[dict[str, float]], window: int) -> dict[str, float]:
    """How the game went, from the training ``history``: the discriminator's highest clean
    accuracy in the first :data:`EARLY_EPOCHS` epochs and its epoch (it told real from
    generated), and the mean clean accuracy of the last ``window`` epochs (where it ended)."""
    from lfdkit.learners.gan.training import balance

    clean = [balance(row) for row in history]
    early = clean[:EARLY_EPOCHS]
    peak = int(np.argmax(early))
    return {
        "peak_clean_accuracy": float(early[peak]),
        "peak_epoch": peak + 1,
        "final_clean_accuracy": float(np.mean(clean[-window:])),
    }


@LEARNERS.register("gan", GanConfig)
class GanLearner(Learner):
    """Conditional GAN over whole trajectories (paper eq. 13-17); parameters:
    :class:`~lfdkit.learners.gan.config.GanConfig`."""

    config: GanConfig
    #: torch trains in float32: its parameters must lie in that range (``lr=1e300`` would
    #: overflow the first Adam step)
    precision = "float32"

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self.output_dir: Path | None = None
        self._labels: list[str | None] = []
        self._generator: Generator | None = None
        #: The generator's weights in numpy, which :meth:`generate` runs (set with the networks).
        self._forward: NumpyGenerator | None = None
        #: Per class, the trajectory :meth:`generate` returns (:meth:`_estimate`).
        self._estimates: dict[tuple[int, str], np.ndarray] = {}
        self._discriminator: Discriminator | None = None
        self._meta: dict[str, Any] = {}
        self._training: dict[str, Any] = {}
        #: Per-epoch losses of the last :meth:`fit` (empty when loaded from a checkpoint).
        self.history: list[dict[str, float]] = []
        self._history_title = ""
        self._upsampling: dict[int, np.ndarray] = {}
        self._times: dict[tuple[int, int], np.ndarray] = {}
        self._resume_path: Path | None = None
        self._data_sha1 = ""

    # -- pipeline hooks ---------------------------------------------------------------------

    resumable = True

    def set_output_dir(self, path: Path) -> None:
        """Where :meth:`fit` writes the training checkpoint ``checkpoint/last.pt`` (the run's
        loggers write :attr:`history` to ``gan_training.csv``, :mod:`lfdkit.loggers`; the
        report draws ``figures/gan_losses.png``, :meth:`draw_figures`)."""
        self.output_dir = Path(path)

    def draw_figures(self, folder: Path, result: Any = None) -> list[Path]:
        """``gan_losses.png``: the last :meth:`fit`'s losses and the discriminator's
        accuracies per epoch (none for a learner loaded from a checkpoint)."""
        from lfdkit.learners.gan import history

        if not self.history:
            return []
        path = folder / history.FIGURE_NAME
        history.plot_losses(self.history, path, title=self._history_title)
        return [path]

    @property
    def checkpoint_path(self) -> Path | None:
        """The training checkpoint this learner writes (``None`` without an output dir)."""
        return None if self.output_dir is None else self.output_dir / TRAINING_CHECKPOINT

    def resume_from(self, path: Path | str) -> None:
        """Make the next :meth:`fit` continue from the training checkpoint ``path`` (a
        ``last.pt`` file, or a run dir holding ``checkpoint/last.pt``).

        :meth:`fit` checks that the checkpoint was trained with the same parameters (only
        ``epochs``, ``progress``, ``threads`` and ``checkpoint_every`` may change) on the same
        training set, and raises :class:`CheckpointError` naming what differs otherwise.
        """
        path = Path(path)
        if path.is_dir():
            path = path / TRAINING_CHECKPOINT
        if not path.is_file():
            raise CheckpointError(
                f"no GAN training checkpoint at {path}; give a run dir that holds "
                f"{TRAINING_CHECKPOINT} or the .pt file itself"
            )
        self._resume_path = path

    @property
    def labels(self) -> list[str | None]:
        return list(self._labels)

    @property
    def draws_samples(self) -> bool:
        return self.config.latent_dim > 0

    # -- training ---------------------------------------------------------------------------

    def _device(self) -> torch.device:
        import torch

        wanted = self.config.device
        if wanted == "auto":
            wanted = "cuda" if torch.cuda.is_available() else "cpu"
        if wanted == "cuda" and not torch.cuda.is_available():
            raise ConfigError("learner 'gan': device=cuda but torch sees no CUDA device")
        return torch.device(wanted)

    def _training_arrays(self, demos: DemoSet) -> tuple[np.ndarray, np.ndarray]:
        """Demonstrations resampled to ``n_points`` and normalised, and their class indices."""
        n = self.config.n_points
        positions = np.stack([resample_demo(d, n).positions for d in demos])
        points = positions.reshape(-1, positions.shape[-1])
        centre = points.mean(axis=0)
        scale = float(np.sqrt(np.mean(np.sum((points - centre) ** 2, axis=1))))
        if not scale > 0:
            raise DataError(
                "learner 'gan': every demonstration point is the same; nothing to learn"
            )
        index = {label: i for i, label in enumerate(self._labels)}
        classes = np.array([index[d.label] for d in demos])
        normalised = (positions - centre) / scale
        deviations = np.concatenate(
            [normalised[classes == k] - normalised[classes == k].mean(0) for k in set(classes)]
        )
        self._meta.update(centre=centre.tolist(), scale=scale, n_dims=int(positions.shape[-1]))
        #: RMS per coordinate of the demos about their class mean (normalised units).
        self._meta["spread"] = float(np.sqrt(np.mean(deviations**2)))
        digest = hashlib.sha1(np.ascontiguousarray(positions, dtype=np.float64).tobytes())
        digest.update(classes.astype(np.int64).tobytes())
        digest.update(json.dumps([str(label) for label in self._labels]).encode())
        self._data_sha1 = digest.hexdigest()
        return normalised, classes

    def _build_networks(self) -> tuple[Generator, Discriminator]:
        from lfdkit.learners.gan.networks import Discriminator, Generator

        c, n_classes, n_dims = self.config, len(self._labels), self._meta["n_dims"]
        generator = Generator(n_classes, c.latent_dim, c.n_points, n_dims, c.width, c.depth)
        discriminator = Discriminator(n_classes, c.n_points, n_dims, c.width, c.depth)
        return generator, discriminator

    def fit(self, demos: DemoSet) -> GanLearner:
        """Train on ``demos`` (any lengths; one class per label)."""
        import torch

        from lfdkit.learners.gan.training import train

        self._labels = demos.labels
        self._meta = {
            "units": demos.units,
            "durations": [
                float(np.mean([d.times[-1] - d.times[0] for d in demos.with_label(label)]))
                for label in self._labels
            ],
            "output_points": [
                int(np.median([d.n_points for d in demos.with_label(label)]))
                for label in self._labels
            ],
        }
        positions, classes = self._training_arrays(demos)
        resume_path, self._resume_path = self._resume_path, None  # for this fit only
        resume = self._read_resume(resume_path) if resume_path is not None else None
        device = self._device()
        cuda_devices = [torch.cuda.current_device()] if device.type == "cuda" else []
        every = self.config.checkpoint_every

        def on_epoch(snapshot: dict[str, Any]) -> None:
            if every and snapshot["epoch"] % every == 0:
                self._write_checkpoint(snapshot, "running")

        with (
            _threads(self.config.threads),
            torch.random.fork_rng(devices=cuda_devices),
            graceful_stop("GAN training") as stop,
        ):
            torch.manual_seed(self.config.seed)
            generator, discriminator = self._build_networks()
            if self.config.template:
                means = [positions[classes == k].mean(0) for k in range(len(self._labels))]
                generator.set_template(torch.as_tensor(np.stack(means), dtype=torch.float32))
            result = train(
                generator.to(device),
                discriminator.to(device),
                torch.as_tensor(positions, dtype=torch.float32, device=device),
                torch.as_tensor(classes, dtype=torch.long, device=device),
                len(self._labels),
                self.config,
                noise_std=self.config.instance_noise * self._meta["spread"],
                progress=self.config.progress,
                stop=stop,
                on_epoch=on_epoch,
                resume=resume,
            )
        self._set_networks(generator.cpu(), discriminator.cpu())
        self.history = result.history
        self._training = {
            "epochs": result.epochs,
            "stopped": result.stopped,
            "message": result.message,
            "device": str(device),
        }
        if result.resumed_epoch:
            self._training["resumed"] = {
                "from": str(resume_path),
                "epoch": result.resumed_epoch,
            }
        if result.history:
            last = result.history[-1]
            self._training["final"] = {
                key: last[key]
                for key in (
                    "dilate",
                    "shape",
                    "temporal",
                    "jerk",
                    "reconstruction",
                    "d_accuracy",
                    "clean_accuracy",
                )
            }
            self._training["balance"] = balance_report(result.history, self.config.patience)
        saved = None
        if result.snapshot is not None:
            status = "interrupted" if result.stopped == "interrupted" else "finished"
            saved = self._write_checkpoint(
                {**result.snapshot, "stopped": result.stopped, "message": result.message}, status
            )
        self._history_title = f"GAN training ({result.epochs} epochs, {result.stopped})"
        if result.stopped == "interrupted":
            self._generator = self._forward = None  # an unfinished run's weights: no model
            raise RunInterrupted(
                f"{result.message}; "
                + (f"checkpoint: {saved}" if saved else "no epoch had completed, nothing saved"),
                result.signal or "SIGINT",
                saved,
                {**self._training, "max_epochs": self.config.epochs},
            )
        return self

    # -- training checkpoints -----------------------------------------------------------------

    def _write_checkpoint(self, snapshot: dict[str, Any], status: str) -> Path | None:
        """Write ``snapshot`` to :attr:`checkpoint_path` (temporary file, fsync, rename)."""
        import torch

        path = self.checkpoint_path
        if path is None:
            return None
        own_folder(path.parent)
        payload = {
            "format": CHECKPOINT_FORMAT,
            "status": status,
            "params": self.params,
            "labels": [None if label is None else str(label) for label in self._labels],
            "data_sha1": self._data_sha1,
            "meta": self._meta,
            "snapshot": snapshot,
        }
        with atomic_path(path) as tmp, tmp.open("wb") as handle:
            torch.save(payload, handle)
            handle.flush()
            os.fsync(handle.fileno())  # on disk before the rename makes it the checkpoint
        return path

    def _read_resume(self, path: Path) -> dict[str, Any]:
        """The snapshot in checkpoint ``path``, checked against this learner and its data."""
        payload = read_torch(
            path,
            "the GAN training checkpoint",
            "; resume from another run or train from scratch",
        )
        if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(
                f"{path} is not an lfdkit GAN training checkpoint (format "
                f"{payload.get('format') if isinstance(payload, dict) else type(payload).__name__!r}"
                f", expected {CHECKPOINT_FORMAT!r})"
            )
        checkpoint_schema.validate_training(payload, path)
        saved = checkpoint_schema.upgraded(payload["params"])
        changed = [
            f"{key}={saved.get(key)!r} there, {value!r} here"
            for key, value in self.params.items()
            if key not in RESUMABLE_CHANGES and saved.get(key) != value
        ]
        if changed:
            raise CheckpointError(
                f"checkpoint {path} was trained with other learner settings: "
                f"{'; '.join(changed)}. Resume with the same settings (only "
                f"{', '.join(RESUMABLE_CHANGES)} may change) or train from scratch"
            )
        labels = [None if label is None else str(label) for label in self._labels]
        n_dims, saved_dims = self._meta["n_dims"], payload["meta"].get("n_dims")
        if payload["labels"] != labels or saved_dims != n_dims:
            raise CheckpointError(
                f"checkpoint {path} was trained on {saved_dims}-D demonstrations of classes "
                f"{payload['labels']}; this run has {n_dims}-D demonstrations of {labels}"
            )
        if payload["data_sha1"] != self._data_sha1:
            raise CheckpointError(
                f"checkpoint {path} was trained on other demonstrations (same classes and dims, "
                "different values): the dataset, its preprocessing, the representation or the "
                "seed changed since. Resume with the config it was trained with"
            )
        snapshot = payload["snapshot"]
        if snapshot["epoch"] > self.config.epochs:
            raise ConfigError(
                f"checkpoint {path} has already trained {snapshot['epoch']} epochs, more than "
                f"learner.epochs={self.config.epochs}; raise learner.epochs"
            )
        log.info("resuming GAN training from %s (epoch %d)", path, snapshot["epoch"])
        return snapshot

    # -- generation -------------------------------------------------------------------------

    def _set_networks(self, generator: Generator, discriminator: Discriminator) -> None:
        """Keep the trained (or loaded) networks, and the generator's numpy copy."""
        from lfdkit.learners.gan.networks import NumpyGenerator

        self._generator, self._discriminator = generator.eval(), discriminator.eval()
        centre = np.asarray(self._meta["centre"])
        self._forward = NumpyGenerator(generator, len(self._labels), self._meta["scale"], centre)
        self._estimates = {}

    def _label_index(self, label: str | None) -> int:
        if self._generator is None:
            raise DataError("learner 'gan' has not been fitted; call fit or load a checkpoint")
        # a class of demonstrations without a label is learnt as None, not as "None"
        return self._labels.index(self.resolve_label(None if label is None else str(label)))

    def _resampling_matrix(self, n_points: int) -> np.ndarray:
        """``(n_points, internal points)`` cubic-spline interpolation in normalised time, so
        resampled trajectories stay smooth (linear interpolation would put kinks, i.e. jerk
        spikes, at every internal sample)."""
        if n_points not in self._upsampling:
            from scipy.interpolate import CubicSpline

            n_internal = self.config.n_points
            spline = CubicSpline(np.linspace(0.0, 1.0, n_internal), np.eye(n_internal))
            self._upsampling[n_points] = np.asfortranarray(spline(np.linspace(0.0, 1.0, n_points)))
        return self._upsampling[n_points]

    def _generate(
        self,
        index: int,
        n: int,
        n_points: int | None,
        seed: int | None,
        temperature: float | None = None,
    ) -> np.ndarray:
        """``(n, n_points, n_dims)`` trajectories of class ``index`` in the input space."""
        assert self._forward is not None
        n_points = self._meta["output_points"][index] if n_points is None else int(n_points)
        if n_points < 2:
            raise DataError(f"learner 'gan': n_points must be at least 2, got {n_points}")
        latent = self._forward.latent_dim
        if seed is None or latent == 0:
            positions = np.broadcast_to(self._estimate(index), (n, *self._forward.shape))
        else:
            from lfdkit.learners.gan.networks import sample_latent

            c = self.config
            scale = c.temperature if temperature is None else temperature
            if (
                isinstance(scale, bool)
                or not isinstance(scale, (int, float, np.floating, np.integer))
                or not (math.isfinite(scale) and scale >= 0)
            ):
                raise DataError(
                    f"learner 'gan': temperature must be a finite number >= 0, got {scale!r}"
                )
            z = sample_latent(
                np.random.default_rng(seed), n, latent, c.latent, scale, c.mixture_noise
            )
            positions = self._forward(index, z)
        if n_points != positions.shape[1]:  # the rows sum to 1: input space in, input space out
            resampling = self._resampling_matrix(n_points)
            # One trajectory: (n_dims, internal) @ (internal, n_points), a matrix product BLAS
            # runs on the calling thread (unlike its matrix-vector products, see networks.py).
            single = (positions[0].T @ resampling.T).T[None] if n == 1 else None
            return resampling @ positions if single is None else single
        return np.array(positions)  # the caller's own (the kept one is read-only)

    def _estimate(self, index: int, kind: str | None = None) -> np.ndarray:
        """``(n_points internal, n_dims)`` summary ``kind`` (``None``: the ``estimate``
        parameter) of class ``index``'s generated trajectories, the one :meth:`generate`
        returns (:mod:`lfdkit.learners.gan.estimates`): computed once for these weights from
        ``estimate_draws`` samples at temperature 1 (seed 0), and kept read-only."""
        kind = self.config.estimate if kind is None else kind
        if kind not in ESTIMATES:
            raise DataError(f"learner 'gan': estimate must be one of {ESTIMATES}, got {kind!r}")
        if (index, kind) not in self._estimates:
            assert self._forward is not None
            latent = self._forward.latent_dim
            if kind == "zero" or latent == 0:
                made = self._forward.at_zero(index)
            else:
                from lfdkit.learners.gan.estimates import densest_mean
                from lfdkit.learners.gan.networks import sample_latent

                rng = np.random.default_rng(0)
                c = self.config
                z = sample_latent(rng, c.estimate_draws, latent, c.latent, 1.0, c.mixture_noise)
                samples = self._forward(index, z)
                made = samples.mean(axis=0) if kind == "mean" else densest_mean(samples)
                made.flags.writeable = False
            self._estimates[(index, kind)] = made
        return self._estimates[(index, kind)]

    def estimate(
        self, label: str | None = None, kind: str | None = None, n_points: int | None = None
    ) -> np.ndarray:
        """``(n_points, n_dims)``: the summary ``kind`` of class ``label``'s generated
        trajectories (``mean``, ``mode`` or ``zero``; ``None``: the ``estimate`` parameter,
        what :meth:`generate` returns), resampled to ``n_points``."""
        index = self._label_index(label)
        made = self._estimate(index, kind)
        n_points = self._meta["output_points"][index] if n_points is None else int(n_points)
        if n_points < 2:
            raise DataError(f"learner 'gan': n_points must be at least 2, got {n_points}")
        made = self._resampling_matrix(n_points) @ made if n_points != len(made) else made.copy()
        return self._positions_only(made)

    def _positions_only(self, made: np.ndarray) -> np.ndarray:
        """``made`` without the columns of the fitted set's channels (orientations, gripper,
        joints: :mod:`lfdkit.channels`), which only :meth:`generate` splits back."""
        layout = self.channel_layout
        return made if layout is None else made[..., : layout.n_dims]

    def generate(self, label: str | None = None, n_points: int | None = None) -> Demonstration:
        """The trajectory of class ``label``, ``n_points`` long (default: the length of that
        class's training demonstrations): the ``estimate`` of the generator's distribution
        (by default its mean, ``E_z[G(c, z)]`` over ``estimate_draws`` samples; ``mode``: one
        path of a class drawn along several; ``zero``: ``G(c, 0)``). :meth:`sample` draws
        from the distribution itself."""
        index = self._label_index(label)
        positions = self._generate(index, 1, n_points, None)[0]
        times = self._times.get((index, len(positions)))
        if times is None:  # kept read-only, and shared by the trajectories of that length
            times = np.linspace(0.0, self._meta["durations"][index], len(positions))
            times.flags.writeable = False
            self._times[(index, len(positions))] = times
        name, units = self._labels[index], self._meta["units"]
        if not positions_usable(positions):  # the full checks, and their error
            return Demonstration(positions, times, name, units, f"gan:{name}")
        # float64 (n_points, n_dims), finite and in range; the time stamps are lfdkit's own
        return Demonstration.trusted(positions, times, name, units, f"gan:{name}")

    def generate_batch(
        self,
        label: str | None = None,
        n: int = 1,
        n_points: int | None = None,
        seed: int | None = 0,
        temperature: float | None = None,
    ) -> np.ndarray:
        """``n`` trajectories ``(n, n_points, n_dims)`` of class ``label`` in one call.

        With ``latent_dim > 0`` each has its own latent vector drawn with ``seed`` (``None``: all
        zero, the trajectory of :meth:`generate`), its noise scaled by ``temperature`` (``None``:
        the ``temperature`` parameter); with ``latent_dim = 0`` all are the same.
        """
        if n < 1:
            raise DataError(f"learner 'gan': generate_batch needs n >= 1, got {n}")
        made = self._generate(self._label_index(label), n, n_points, seed, temperature)
        return self._positions_only(made)

    def sample(
        self,
        label: str | None = None,
        n: int = 1,
        n_points: int | None = None,
        seed: int = 0,
        temperature: float | None = None,
    ) -> np.ndarray:
        """``n`` distinct trajectories ``(n, n_points, n_dims)`` of class ``label``, one per
        latent vector drawn with ``seed`` (all the same when ``latent_dim`` is 0). The latent
        noise is scaled by ``temperature`` (``None``: the learner's ``temperature``, 1 by
        default; 1: the distribution trained on; 0: only the ``latent_dim`` codes)."""
        return self.generate_batch(label, n, n_points, seed, temperature)

    # -- checkpoints ------------------------------------------------------------------------

    def save(self, path: Path) -> None:
        """``learner.json`` (parameters, labels, normalisation) and ``gan.pt`` (weights)."""
        import torch

        if self._generator is None or self._discriminator is None:
            raise DataError("learner 'gan' has not been fitted; nothing to save")
        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        meta = {
            "learner": "gan",
            "params": self.params,
            "labels": self._labels,
            **self._meta,
            "training": self._training,
        }
        write_text(path / META_FILE, json.dumps(meta, indent=2))
        weights = {
            "generator": self._generator.state_dict(),
            "discriminator": self._discriminator.state_dict(),
        }
        with atomic_path(path / WEIGHTS_FILE) as tmp:
            torch.save(weights, tmp)

    @classmethod
    def load(cls, path: Path) -> GanLearner:
        """A learner ready to generate from a folder written by :meth:`save`."""
        path = Path(path)
        try:
            meta = read_json(path / META_FILE)
        except (OSError, ValueError) as err:
            raise CheckpointError(f"cannot read a 'gan' checkpoint in {path}: {err}") from err
        checkpoint_schema.validate_learner(meta, path / META_FILE)
        weights = read_torch(path / WEIGHTS_FILE, "the GAN weights")
        checkpoint_schema.validate_weights(weights, meta, path / WEIGHTS_FILE)
        learner = cls(**checkpoint_schema.upgraded(meta["params"]))
        learner._labels = list(meta["labels"])
        learner._meta = {
            key: meta[key]
            for key in ("units", "durations", "output_points", "centre", "scale", "n_dims")
        }
        learner._training = meta.get("training", {})
        generator, discriminator = learner._build_networks()
        try:
            state = weights.get("generator") if isinstance(weights, dict) else None
            if isinstance(state, dict):  # saved before generators had a template: none
                state.setdefault("template", generator.template)
            generator.load_state_dict(weights["generator"])
            discriminator.load_state_dict(weights["discriminator"])
        except (KeyError, RuntimeError) as err:
            raise CheckpointError(
                f"the weights in {path / WEIGHTS_FILE} do not fit the networks described in "
                f"{path / META_FILE}: {err}"
            ) from err
        learner._set_networks(generator, discriminator)
        return learner

    def check_compatible(self, params: dict[str, Any], path: Path) -> None:
        """Raise :class:`CheckpointError` if this loaded learner's networks are not the ones
        ``params`` (a config's learner node) describe: ``n_points``, ``latent_dim``, ``width``
        and ``depth`` must agree."""
        own = self.params
        changed = [
            f"{key}={own[key]!r} there, {params[key]!r} here"
            for key in ARCHITECTURE
            if key in params and params[key] != own[key]
        ]
        if changed:
            raise CheckpointError(
                f"the GAN in {path} was trained with other network settings: "
                f"{'; '.join(changed)}. Set them to the checkpoint's values (its "
                f"{META_FILE} lists them) or train a new model"
            )

    def report(self) -> dict[str, Any]:
        """Training summary (epochs, why it stopped, final losses, time) for ``metrics.json``."""
        return {
            **self._training,
            "n_labels": len(self._labels),
            "n_points_internal": self.config.n_points,
        }
