"""The GAN training loop: eq. 16 for the generator, the standard GAN loss for the discriminator.

Each step draws ``batch_size`` demonstrations (with replacement) from the training set and as
many generated trajectories of the same classes, updates the discriminator on them, then the
generator with

    L_G = a1 * adversarial + a2 * DILATE(pairs) + a3 * jerk + a4 * |pairs|^2

``adversarial`` is the non-saturating ``-log D(G(c, z))`` of the generated trajectories. The
discriminator's loss is the standard one plus the R1 penalty ``r1 / 2 * |grad_x D(x)|^2`` on real
trajectories (Mescheder et al. 2018), which keeps its gradients smooth where the data are and
lets the game settle instead of oscillating. DILATE and the mean squared distance (``a4``, not
in the paper) compare pairs of generated and real trajectories chosen by ``pairing``:

* ``cover`` (default): each real trajectory with the nearest (mean squared distance) of
  ``latent_draws`` trajectories generated for its class. Every demonstration keeps a sample near
  it, so no path of a class is dropped (the adversarial game alone collapses a class drawn
  along two paths onto one); the rest of the latent space is shaped by the adversary alone.
* ``random`` (the paper): each generated trajectory with the real one it was drawn beside;
  this pulls every sample towards a barycentre of the class.
* ``nearest``: ``cover``, plus one more sample per real trajectory compared with its nearest
  real one (IMLE both ways): samples are held onto the demonstrations.

``jerk`` is the mean squared jerk of every generated trajectory of the step. The discriminator
may see its inputs with Gaussian *instance noise* (``instance_noise``, 0 by default); its
*clean accuracy* (real against generated, without that noise) is logged beside the accuracy it
trains on. Training stops after ``epochs`` or earlier, once the clean accuracy has stayed within
``accuracy_tolerance`` of 0.5 for ``patience`` epochs and the generator's ``objective`` (its
loss without the adversarial term) has not improved by a relative ``min_delta`` for as long,
never before ``min_epochs``. A NaN or exploding loss stops training and restores the weights of
the last good epoch.

After every completed epoch :func:`train` can hand a *snapshot* to a callback: the networks,
their EMA, both optimisers, the history and torch's random state. Training started from a
snapshot (``resume=``) continues exactly as the uninterrupted run would have. A stop request
(:class:`lfdkit.interrupt.StopRequest`, set by Ctrl-C/SIGTERM) ends training between two steps;
the networks go back to the last completed epoch, whose snapshot the result carries.
"""

from __future__ import annotations

import copy
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import torch
import torch.nn.functional as F

from lfdkit.errors import LfdError
from lfdkit.interrupt import StopRequest
from lfdkit.learners.gan.config import GanConfig
from lfdkit.learners.gan.dilate import dilate, jerk
from lfdkit.learners.gan.networks import Discriminator, Generator, latent_codes

log = logging.getLogger(__name__)

#: Per-epoch columns of :attr:`TrainingResult.history` (and of the CSV log). ``d_accuracy``
#: is the accuracy the discriminator trains on (with instance noise, if any), ``clean_accuracy``
#: the same without noise: the balance the stop rule watches.
HISTORY_COLUMNS = (
    "epoch",
    "loss_d",
    "loss_g",
    "adversarial",
    "r1",
    "dilate",
    "shape",
    "temporal",
    "jerk",
    "reconstruction",
    "objective",
    "d_accuracy",
    "clean_accuracy",
    "seconds",
)


class TrainingDivergedError(LfdError):
    """The losses became NaN or exploded before a single epoch completed."""


@dataclass
class TrainingResult:
    history: list[dict[str, float]] = field(default_factory=list)
    stopped: str = "max_epochs"  # "converged", "max_epochs", "diverged" or "interrupted"
    message: str = ""
    seconds: float = 0.0
    #: The snapshot of the last completed epoch (``None`` if none completed).
    snapshot: dict[str, Any] | None = None
    #: The signal that interrupted training (``"SIGINT"``/``"SIGTERM"``), if one did.
    signal: str | None = None
    #: The epoch training started from (0, or the resumed snapshot's epoch).
    resumed_epoch: int = 0

    @property
    def epochs(self) -> int:
        return len(self.history)


def _one_hot(labels: torch.Tensor, n_classes: int) -> torch.Tensor:
    return F.one_hot(labels, n_classes).to(torch.float32)


def balance(row: dict[str, float]) -> float:
    """The discriminator accuracy an epoch's ``row`` is judged by: the clean one (histories of
    checkpoints written before it was logged have only ``d_accuracy``)."""
    return row.get("clean_accuracy", row["d_accuracy"])


def _settled(history: list[dict[str, float]], cfg: GanConfig) -> bool:
    """The clean accuracy near 0.5 and the objective not improving, over the last ``patience``
    epochs, after ``min_epochs``."""
    if len(history) < max(cfg.min_epochs, cfg.patience + 1):
        return False
    window = history[-cfg.patience :]
    if abs(sum(balance(row) for row in window) / len(window) - 0.5) > cfg.accuracy_tolerance:
        return False
    best_before = min(row["objective"] for row in history[: -cfg.patience])
    best_recent = min(row["objective"] for row in window)
    return best_recent > best_before - cfg.min_delta * abs(best_before)


class _Trainer:
    def __init__(
        self,
        generator: Generator,
        discriminator: Discriminator,
        data: torch.Tensor,
        labels: torch.Tensor,
        n_classes: int,
        cfg: GanConfig,
        noise_std: float,
    ) -> None:
        self.G, self.D, self.data, self.labels = generator, discriminator, data, labels
        self.n_classes, self.cfg, self.noise_std = n_classes, cfg, noise_std
        self.opt_g = torch.optim.Adam(generator.parameters(), lr=cfg.lr)
        self.opt_d = torch.optim.Adam(discriminator.parameters(), lr=cfg.lr_discriminator or cfg.lr)
        self.ema = copy.deepcopy(generator).requires_grad_(False)

    def update_ema(self) -> None:
        with torch.no_grad():
            for averaged, current in zip(self.ema.parameters(), self.G.parameters(), strict=True):
                averaged.lerp_(current, 1.0 - self.cfg.ema_decay)

    def blur(self, trajectories: torch.Tensor) -> torch.Tensor:
        """``trajectories`` with the discriminator's instance noise added."""
        if self.noise_std == 0:
            return trajectories
        return trajectories + self.noise_std * torch.randn_like(trajectories)

    def discriminator_step(
        self, real: torch.Tensor, fake: torch.Tensor, condition: torch.Tensor
    ) -> dict[str, torch.Tensor]:
        """One update of the discriminator on ``real`` and (detached) ``fake`` trajectories:
        the standard loss plus the R1 penalty on the real ones."""
        seen_real = self.blur(real).requires_grad_(self.cfg.r1 > 0)
        seen_fake = self.blur(fake)
        logit_real = self.D(seen_real, condition)
        logit_fake = self.D(seen_fake, condition)
        loss_d = F.softplus(-logit_real).mean() + F.softplus(logit_fake).mean()
        r1 = torch.zeros((), device=real.device)
        if self.cfg.r1 > 0:
            (grad,) = torch.autograd.grad(logit_real.sum(), seen_real, create_graph=True)
            r1 = grad.pow(2).flatten(1).sum(dim=1).mean()
        self.opt_d.zero_grad(set_to_none=True)
        (loss_d + 0.5 * self.cfg.r1 * r1).backward()
        self.opt_d.step()
        with torch.no_grad():
            accuracy = _accuracy(logit_real, logit_fake)
            if self.noise_std == 0:
                clean = accuracy
            else:
                clean = _accuracy(self.D(real, condition), self.D(fake, condition))
        return {"loss_d": loss_d, "r1": r1, "d_accuracy": accuracy, "clean_accuracy": clean}

    def step(self) -> dict[str, float]:
        cfg = self.cfg
        index = torch.randint(len(self.data), (cfg.batch_size,), device=self.data.device)
        real, condition = self.data[index], _one_hot(self.labels[index], self.n_classes)
        z = latent_codes(
            cfg.batch_size, self.G.latent_dim, cfg.latent, real.device, noise=cfg.mixture_noise
        )
        fake = self.G(condition, z)
        values = self.discriminator_step(real, fake.detach(), condition)

        if cfg.alpha_adversarial > 0:
            adversarial = F.softplus(-self.D(self.blur(fake), condition)).mean()
        else:  # logged only: no graph, so the discriminator sends the generator no gradient
            with torch.no_grad():
                adversarial = F.softplus(-self.D(self.blur(fake), condition)).mean()
        if cfg.pairing == "random":
            compared, targets, smoothed = fake, real, fake
        else:
            compared, targets = self.matched_pairs(index)
            smoothed = torch.cat([fake, compared])
        terms = dilate(compared, targets, cfg.beta, cfg.gamma, cfg.backend)  # type: ignore[arg-type]
        dilate_loss, jerk_loss = terms.loss.mean(), jerk(smoothed).mean()
        reconstruction = (compared - targets).pow(2).sum(dim=-1).mean()
        objective = (
            cfg.alpha_dilate * dilate_loss
            + cfg.alpha_jerk * jerk_loss
            + cfg.alpha_reconstruction * reconstruction
        )
        loss_g = objective
        if cfg.alpha_adversarial > 0:
            loss_g = loss_g + cfg.alpha_adversarial * adversarial
        self.opt_g.zero_grad(set_to_none=True)
        loss_g.backward()
        self.opt_g.step()
        self.update_ema()
        values.update(
            loss_g=loss_g,
            adversarial=adversarial,
            dilate=dilate_loss,
            shape=terms.shape.mean(),
            temporal=terms.temporal.mean(),
            jerk=jerk_loss,
            reconstruction=reconstruction,
            objective=objective,
        )
        return {key: float(value.detach()) for key, value in values.items()}

    def matched_pairs(self, index: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Generated and real trajectories paired by nearness (mean squared pointwise
        distance), for ``pairing`` ``cover`` and ``nearest``: every real one ``data[index]``
        with the nearest of ``latent_draws`` trajectories generated for its class (some sample
        follows every demonstration: coverage), ``(batch, n_points, n_dims)`` each; under
        ``nearest`` also one more generated trajectory per real one with the nearest real
        trajectory of its class in the whole training set (samples stay on the demonstrations),
        ``(2 batch, ...)``. With the mixture latent the draws of a real trajectory take
        ``latent_draws`` different codes (all of them when it equals ``latent_dim``). The draws
        are generated without a graph; only the matched ones are generated again with one."""
        cfg, data, labels = self.cfg, self.data, self.labels
        real, draws = data[index], cfg.latent_draws
        extra = 1 if cfg.pairing == "nearest" else 0
        classes = labels[index].repeat_interleave(draws + extra)
        z = latent_codes(
            len(classes),
            self.G.latent_dim,
            cfg.latent,
            data.device,
            draws + extra,
            cfg.mixture_noise,
        )
        z = z.view(len(index), draws + extra, -1)
        condition = _one_hot(labels[index], self.n_classes)
        rows = torch.arange(len(index), device=data.device)
        with torch.no_grad():  # the draws that are not chosen get no gradient: no graph
            made = self.G(_one_hot(classes, self.n_classes), z.flatten(0, 1))
            made = made.view(len(index), draws + extra, *real.shape[1:])
            to_real = (made[:, :draws] - real[:, None]).pow(2).sum(-1).mean(-1)  # (batch, draws)
            chosen = z[rows, to_real.argmin(dim=1)]
            if extra:
                free = made[:, draws]
                to_data = (free[:, None] - data[None]).pow(2).sum(-1).mean(-1)  # (batch, n_data)
                other_class = labels[None, :] != labels[index][:, None]
                nearest_real = to_data.masked_fill(other_class, math.inf).argmin(dim=1)
        if not extra:
            return self.G(condition, chosen), real
        compared = self.G(torch.cat([condition, condition]), torch.cat([chosen, z[:, draws]]))
        return compared, torch.cat([real, data[nearest_real]])

    def state(self) -> dict[str, Any]:
        return copy.deepcopy(
            {
                "G": self.G.state_dict(),
                "ema": self.ema.state_dict(),
                "D": self.D.state_dict(),
                "opt_g": self.opt_g.state_dict(),
                "opt_d": self.opt_d.state_dict(),
            }
        )

    def restore(self, state: dict[str, Any]) -> None:
        self.G.load_state_dict(state["G"])
        self.ema.load_state_dict(state["ema"])
        self.D.load_state_dict(state["D"])
        self.opt_g.load_state_dict(state["opt_g"])
        self.opt_d.load_state_dict(state["opt_d"])


def _accuracy(logit_real: torch.Tensor, logit_fake: torch.Tensor) -> torch.Tensor:
    """The fraction of real trajectories called real and generated ones called generated."""
    return 0.5 * ((logit_real > 0).float().mean() + (logit_fake < 0).float().mean())


def _divergence(row: dict[str, float], reference: float | None, factor: float) -> str | None:
    """Why ``row`` counts as diverged (``None`` if it does not)."""
    bad = [key for key in ("loss_d", "loss_g", "dilate") if not math.isfinite(row[key])]
    if bad:
        return f"{', '.join(bad)} became NaN or infinite"
    if reference is not None and abs(row["loss_g"]) > factor * (abs(reference) + 1.0):
        return (
            f"the generator loss exploded to {row['loss_g']:.3g} "
            f"(first epoch: {reference:.3g}, limit: {factor:g} times that)"
        )
    return None


def _snapshot(
    trainer: _Trainer, result: TrainingResult, reference: float | None, seconds: float
) -> dict[str, Any]:
    """Everything needed to continue after the epoch just completed."""
    snapshot: dict[str, Any] = {
        "epoch": result.epochs,
        "trainer": trainer.state(),
        "history": [dict(row) for row in result.history],
        "reference": reference,
        "seconds": seconds,
        "rng": torch.get_rng_state(),
    }
    if trainer.data.is_cuda:
        snapshot["cuda_rng"] = torch.cuda.get_rng_state(trainer.data.device)
    return snapshot


def _restore_snapshot(trainer: _Trainer, snapshot: dict[str, Any]) -> None:
    trainer.restore(snapshot["trainer"])
    torch.set_rng_state(snapshot["rng"])
    if trainer.data.is_cuda and "cuda_rng" in snapshot:
        torch.cuda.set_rng_state(snapshot["cuda_rng"], trainer.data.device)


def train(
    generator: Generator,
    discriminator: Discriminator,
    data: torch.Tensor,
    labels: torch.Tensor,
    n_classes: int,
    cfg: GanConfig,
    noise_std: float = 0.0,
    progress: bool = False,
    stop: StopRequest | None = None,
    on_epoch: Callable[[dict[str, Any]], None] | None = None,
    resume: dict[str, Any] | None = None,
) -> TrainingResult:
    """Train in place on ``data`` ``(n_demos, n_points, n_dims)`` with class indices ``labels``
    ``(n_demos,)``, with the ``gan`` learner's parameters ``cfg``; ``noise_std`` is the
    standard deviation of the discriminator's instance noise in ``data``'s units (``cfg``'s
    ``instance_noise`` times the data's spread); uses (and advances) torch's global random state.

    ``on_epoch(snapshot)`` is called after every completed epoch; ``resume`` is such a snapshot
    to continue from; ``stop`` is polled between steps (see the module doc).
    """
    from tqdm.auto import tqdm

    trainer = _Trainer(generator, discriminator, data, labels, n_classes, cfg, noise_std)
    steps = cfg.steps_per_epoch or max(1, math.ceil(len(data) / cfg.batch_size))
    result = TrainingResult()
    started = time.perf_counter()
    previous_seconds = 0.0
    good_state = None
    reference = None
    if resume is not None:
        _restore_snapshot(trainer, resume)
        result.history = [dict(row) for row in resume["history"]]
        result.resumed_epoch = int(resume["epoch"])
        reference, previous_seconds = resume["reference"], float(resume["seconds"])
        good_state = resume
        if resume.get("stopped") in ("converged", "diverged"):
            result.stopped, result.message = resume["stopped"], resume.get("message", "")
    first = result.epochs + 1
    finished = result.stopped in ("converged", "diverged")
    # disable=None: a bar on terminals only, not in logs and captured output.
    bar = tqdm(
        range(first, cfg.epochs + 1 if not finished else first),
        desc="gan",
        unit="epoch",
        initial=first - 1,
        total=cfg.epochs,
        disable=None if progress else True,
        # No time left: the total is the cap, and the stop rule usually ends training well
        # before it (median 114 of 300 epochs on the 30 LASA shapes), so an ETA would mislead.
        bar_format="{desc}: {n_fmt}/{total_fmt} epochs at most [{elapsed}, {rate_fmt}{postfix}]",
    )
    for epoch in bar:
        epoch_started = time.perf_counter()
        rows = []
        try:
            for _ in range(steps):
                if stop is not None and stop.requested:
                    break
                rows.append(trainer.step())
        except KeyboardInterrupt:  # outside the main thread, or a handler-less Ctrl-C
            result.signal = "SIGINT"
        if len(rows) < steps and result.signal is None and stop is not None:
            result.signal = stop.signal  # stopped between two steps of this epoch
        if result.signal is not None:
            result.stopped = "interrupted"
            result.message = (
                f"GAN training interrupted by {result.signal} during epoch {epoch}; "
                f"kept epoch {epoch - 1}"
            )
            if good_state is not None:
                _restore_snapshot(trainer, good_state)
            log.warning(result.message)
            break
        row = {key: sum(r[key] for r in rows) / steps for key in rows[0]}
        row = {"epoch": float(epoch), **row, "seconds": time.perf_counter() - epoch_started}
        row = {key: row[key] for key in HISTORY_COLUMNS}  # the CSV log's column order
        reason = _divergence(row, reference, cfg.divergence_factor)
        if reason is not None:
            if good_state is None:
                bar.close()
                raise TrainingDivergedError(
                    f"GAN training diverged in its first epoch: {reason}. Lower learner.lr, "
                    "raise learner.gamma or lower the loss weights"
                )
            trainer.restore(good_state["trainer"])
            result.stopped = "diverged"
            result.message = (
                f"GAN training diverged at epoch {epoch}: {reason}; kept the weights of "
                f"epoch {epoch - 1}"
            )
            log.warning(result.message)
            break
        reference = row["loss_g"] if reference is None else reference
        result.history.append(row)
        good_state = _snapshot(
            trainer, result, reference, previous_seconds + time.perf_counter() - started
        )
        if on_epoch is not None:
            on_epoch(good_state)
        bar.set_postfix(d_acc=f"{balance(row):.2f}", dilate=f"{row['dilate']:.3g}", refresh=False)
        if _settled(result.history, cfg):
            result.stopped = "converged"
            result.message = (
                f"stopped at epoch {epoch}: the discriminator's clean accuracy within "
                f"{cfg.accuracy_tolerance} of 0.5 and the objective flat for {cfg.patience} epochs"
            )
            break
    bar.close()
    result.snapshot = good_state
    if result.stopped != "interrupted":
        generator.load_state_dict(trainer.ema.state_dict())
    result.seconds = previous_seconds + time.perf_counter() - started
    return result
