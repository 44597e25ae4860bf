"""The ``gan`` learner's parameters: one field per parameter, with its default, type, range and
meaning. The ``learner=gan`` option is made from it; training and the learner read them here."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from lfdkit.budget import check_memory, gan_training_bytes
from lfdkit.learners.base import LearnerConfig
from lfdkit.schema import param


@dataclass(frozen=True)
class GanConfig(LearnerConfig):
    n_points: int = param(
        32,
        "samples of the trajectories the networks see and produce (the demonstrations are "
        "resampled to it; generation resamples back to the length asked for)",
        ge=4,
    )
    latent_dim: int = param(
        4,
        "size of the generator's latent noise vector; 0 (the paper: the class is the "
        "generator's only input) makes the generator deterministic",
        ge=0,
    )
    width: int = param(512, "hidden units per layer of both networks", ge=1)
    depth: int = param(1, "hidden layers of both networks", ge=1)
    epochs: int = param(
        300, "maximum training epochs (one epoch: steps_per_epoch batches)", ge=1, resumable=True
    )
    batch_size: int = param(64, "demonstrations per batch (drawn with replacement)", ge=1)
    steps_per_epoch: int | None = param(
        5, "batches per epoch (null: training-set size / batch_size)", ge=1
    )
    lr: float = param(
        1e-3,
        "Adam learning rate of the generator (and of the discriminator by default; the paper: "
        "1e-4, learner=gan_paper)",
        gt=0,
    )
    alpha_adversarial: float = param(
        1.0, "weight a1 of the adversarial term of the generator's loss", ge=0
    )
    alpha_dilate: float = param(1.0, "weight a2 of DILATE", ge=0)
    alpha_jerk: float = param(
        1e-8,
        "weight a3 of the mean squared jerk (third derivative in normalised time, positions "
        "in the learner's normalised units; about 1e5 for a smooth letter)",
        ge=0,
    )
    alpha_reconstruction: float = param(
        10.0,
        "weight a4 of the mean squared pointwise distance between each generated trajectory "
        "and the real one it is compared with (not in the paper: it keeps the demonstrations' "
        "timing, which DILATE's shape term ignores)",
        ge=0,
    )
    r1: float = param(
        1.0,
        "weight of the R1 penalty on the discriminator: r1 / 2 times its squared input gradient "
        "at real trajectories (normalised units); 0: none",
        ge=0,
    )
    instance_noise: float = param(
        0.0,
        "standard deviation of the Gaussian noise on the discriminator's inputs, in units of "
        "the demonstrations' RMS spread about their class's mean (per coordinate); 0: none",
        ge=0,
    )
    lr_discriminator: float | None = param(
        None, "Adam learning rate of the discriminator (null: lr)", gt=0
    )
    template: bool = param(
        False,
        "the generator adds each class's mean training trajectory to its output (a fixed skip "
        "connection: the MLP learns deviations from the mean); false: the paper's plain MLP",
    )
    beta: float = param(
        0.5, "DILATE's weight of the shape term against the temporal term", ge=0, le=1
    )
    gamma: float = param(0.01, "soft-DTW smoothing, in squared normalised position units", gt=0)
    accuracy_tolerance: float = param(
        0.1,
        "training stops early once the discriminator's clean accuracy (real against generated, "
        "without instance noise), averaged over patience epochs, is within this of 0.5 while "
        "the generator's objective (its loss without the adversarial term) improved by less "
        "than the relative min_delta",
        ge=0,
        le=0.5,
    )
    patience: int = param(20, "epochs of the early-stopping window", ge=1)
    min_delta: float = param(1e-3, "relative improvement of the objective that counts", ge=0)
    min_epochs: int = param(50, "never stop before this many epochs", ge=0)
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
        resumable=True,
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
        resumable=True,
    )
    progress: bool = param(True, "show a progress bar while training", resumable=True)
    pairing: Literal["cover", "random", "nearest"] = param(
        "cover",
        "which generated and real trajectories DILATE and the MSE term compare: cover, each "
        "real trajectory with the nearest of latent_draws samples of its class (every "
        "demonstration keeps a sample near it, so no path of a class is dropped; needs "
        "latent_dim > 0); random (the paper), each sample with the real trajectory it was drawn "
        "beside (pulls every sample towards the class's barycentre); nearest, cover plus each "
        "of as many more samples with its nearest real trajectory (holds samples onto the "
        "demonstrations)",
    )
    latent_draws: int = param(
        32,
        "samples drawn per real trajectory under pairing cover or nearest (the more, the fewer "
        "samples the pairing holds and the more the adversary shapes)",
        ge=1,
    )
    latent: Literal["gaussian", "mixture"] = param(
        "gaussian",
        "distribution of the latent vectors: gaussian (standard normal: a connected mass the "
        "generator spreads along and between the demonstrations) or mixture (one of latent_dim "
        "codes plus a little noise: clusters the generator maps onto separate paths, for a class "
        "drawn along several; experiment=gan_modes)",
    )
    mixture_noise: float = param(
        0.075,
        "under latent mixture, the standard deviation of the Gaussian about each code (the "
        "codes are unit vectors, sqrt(2) apart)",
        ge=0,
    )
    temperature: float = param(
        1.0,
        "sample() scales the latent noise by this (training does not: the truncation trick); "
        "below 1 the draws keep to the middle of the latent mass, 1: the training distribution",
        ge=0,
        resumable=True,
    )
    estimate: Literal["mean", "mode", "zero"] = param(
        "mean",
        "the trajectory generate() returns, computed from the trained generator: mean, the "
        "pointwise mean of estimate_draws samples (E_z[G(c, z)], the expected trajectory); "
        "mode, the densest of those samples' region (mean shift: one path of a class drawn "
        "along several); zero, the generator at latent vector 0",
        resumable=True,
    )
    estimate_draws: int = param(
        1024,
        "samples (at temperature 1, fixed seed) the mean and mode estimates use",
        ge=1,
        resumable=True,
    )

    def check(self) -> None:
        if self.pairing != "random" and self.latent_dim == 0:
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
