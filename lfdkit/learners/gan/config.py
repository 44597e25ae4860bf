"""The ``gan`` learner's parameters (``conf/learner/gan.yaml``): one field per parameter, with
its default, type, range and meaning. Training and the learner read them from here."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from lfdkit.budget import check_memory, gan_training_bytes
from lfdkit.schema import Config, param


@dataclass(frozen=True)
class GanConfig(Config):
    n_points: int = param(
        32,
        "samples of the trajectories the networks see and produce (the demonstrations are "
        "resampled to it; generation resamples back to the length asked for)",
        ge=4,
    )
    latent_dim: int = param(
        8,
        "size of the generator's latent noise vector; 0 (the paper: the class is the "
        "generator's only input) makes the generator deterministic",
        ge=0,
    )
    width: int = param(512, "hidden units per layer of both networks", ge=1)
    depth: int = param(1, "hidden layers of both networks", ge=1)
    epochs: int = param(300, "maximum training epochs (one epoch: steps_per_epoch batches)", ge=1)
    batch_size: int = param(64, "demonstrations per batch (drawn with replacement)", ge=1)
    steps_per_epoch: int | None = param(
        5, "batches per epoch (null: training-set size / batch_size)", ge=1
    )
    lr: float = param(
        1e-3, "Adam learning rate of the generator (and of the discriminator by default)", gt=0
    )
    alpha_adversarial: float = param(
        0.01, "weight a1 of the adversarial term of the generator's loss", ge=0
    )
    alpha_dilate: float = param(1.0, "weight a2 of DILATE", ge=0)
    alpha_jerk: float = param(
        1e-9,
        "weight a3 of the mean squared jerk (third derivative in normalised time, positions "
        "in the learner's normalised units)",
        ge=0,
    )
    alpha_reconstruction: float = param(
        30.0,
        "weight a4 of the mean squared pointwise distance between each generated trajectory "
        "and the real one it is compared with (not in the paper: it keeps the demonstrations' "
        "timing, which DILATE's shape term ignores)",
        ge=0,
    )
    instance_noise: float = param(
        10.0,
        "standard deviation of the Gaussian noise on the discriminator's inputs, in units of "
        "the demonstrations' RMS spread about their class's mean (per coordinate); 0: none",
        ge=0,
    )
    lr_discriminator: float | None = param(
        1e-4, "Adam learning rate of the discriminator (null: lr)", gt=0
    )
    template: bool = param(
        True,
        "the generator adds each class's mean training trajectory to its output (a fixed skip "
        "connection: the MLP learns deviations from the mean); false: the paper's plain MLP",
    )
    beta: float = param(
        0.9, "DILATE's weight of the shape term against the temporal term", ge=0, le=1
    )
    gamma: float = param(0.001, "soft-DTW smoothing, in squared normalised position units", gt=0)
    accuracy_tolerance: float = param(
        0.1,
        "training stops early once the discriminator's accuracy has stayed within this of 0.5 "
        "for patience epochs while the generator's objective (its loss without the adversarial "
        "term) improved by less than the relative min_delta",
        ge=0,
        le=0.5,
    )
    patience: int = param(20, "epochs of the early-stopping window", ge=1)
    min_delta: float = param(1e-3, "relative improvement of the objective that counts", ge=0)
    min_epochs: int = param(150, "never stop before this many epochs", ge=0)
    divergence_factor: float = param(
        1e4,
        "a generator loss this many times the first epoch's counts as diverged (training "
        "stops and keeps the last good weights)",
        gt=1,
    )
    seed: int = param(0, "seed of initialisation, batches and latent noise")
    device: Literal["auto", "cpu", "cuda"] = param("auto", "auto: CUDA when available")
    backend: Literal["auto", "numba", "torch"] = param(
        "auto", "soft-DTW kernels: auto (numba on CPU, torch on GPU), numba or torch"
    )
    threads: int = param(
        1,
        "CPU threads of torch and numba while training (restored afterwards; their pools spin "
        "against each other and against other processes on few cores)",
        ge=1,
    )
    ema_decay: float = param(
        0.99,
        "the generator kept for generation is the moving average of its weights (this decay "
        "per step; 0: the last weights)",
        ge=0,
        lt=1,
    )
    checkpoint_every: int = param(
        10,
        "write the training checkpoint every this many epochs (0: only when training ends or "
        "is interrupted); needs an output dir, which the pipeline sets",
        ge=0,
    )
    progress: bool = param(True, "show a progress bar while training")
    pairing: Literal["random", "nearest"] = param(
        "nearest",
        "what each generated trajectory's DILATE and MSE compare it with: random, the real "
        "trajectory of its class it was drawn beside (with latent noise this pulls every sample "
        "to the class's mean); nearest (a class drawn along several paths; needs latent_dim > "
        "0): each real trajectory with the nearest of latent_draws samples of its class and "
        "each sample with its nearest real trajectory (IMLE-style: samples cover every path and "
        "stay on one), while the generator at latent vector 0, which generate() returns, is "
        "compared with its class's mean training trajectory by the MSE term and with random "
        "real trajectories by mean_dilate times DILATE, has the jerk term too, and learns the "
        "class's pointwise mean (the full DILATE weight would pull it onto a DTW barycentre of "
        "the paths)",
    )
    mean_dilate: float = param(
        0.1,
        "under pairing nearest, the weight (relative to alpha_dilate) of DILATE between the "
        "generator at latent vector 0, which generate() returns, and random real trajectories "
        "of its class; 0: the MSE term alone (the class's pointwise mean); a little sharpens "
        "the shape the mean blurs where the demonstrations' timing differs",
        ge=0,
    )
    latent_draws: int = param(8, "samples drawn per real trajectory under pairing nearest", ge=1)
    latent: Literal["gaussian", "mixture"] = param(
        "mixture",
        "distribution of the latent vectors: gaussian (standard normal) or mixture (one of "
        "latent_dim codes plus a little noise, clusters the generator maps onto separate paths)",
    )
    temperature: float = param(
        0.5,
        "sample() scales the latent noise by this (training does not: the truncation trick); "
        "below 1 the draws keep to the middle of the latent mass training shaped, away from "
        "the rarely seen tails that map between paths; 0: the bare codes (latent_dim distinct "
        "trajectories per class), 1: the training distribution",
        ge=0,
    )

    def check(self) -> None:
        if self.pairing == "nearest" and self.latent_dim == 0:
            self.fail(
                "pairing must be 'random' without latent noise (latent_dim 0: every sample is "
                f"the same), got {self.pairing!r}"
            )
        check_memory(
            gan_training_bytes(
                self.n_points, self.latent_dim, self.width, self.depth, self.batch_size
            ),
            "learner 'gan'",
            "lower learner.width, n_points or batch_size",
        )
