"""The training log of the GAN as a figure of the loss curves (the per-epoch rows go to the run's
loggers, :mod:`lfdkit.loggers`: ``gan_training.csv``)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from lfdkit.atomic import atomic_path, own_folder
from lfdkit.learners.gan.training import HISTORY_COLUMNS

FIGURE_NAME = "gan_losses.png"


def plot_losses(history: Sequence[dict[str, float]], path: Path, title: str = "") -> Path:
    """Three panels: adversarial losses, the generator's reconstruction terms, and the
    discriminator's clean accuracy (and the one it trains on, where instance noise makes them
    differ) against the 0.5 it should settle at."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [row["epoch"] for row in history]
    series = {key: [row.get(key, math.nan) for row in history] for key in HISTORY_COLUMNS}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for key, label in (("loss_d", "discriminator"), ("adversarial", "generator (adversarial)")):
        axes[0].plot(epochs, series[key], label=label)
    axes[0].set_title("adversarial losses")
    for key, label in (
        ("dilate", "DILATE"),
        ("shape", "shape (soft-DTW)"),
        ("temporal", "temporal"),
    ):
        axes[1].plot(epochs, series[key], label=label)
    axes[1].set_yscale("symlog", linthresh=1e-2)  # soft-DTW can be negative
    axes[1].set_title("reconstruction terms")
    clean = [row.get("clean_accuracy", row["d_accuracy"]) for row in history]
    axes[2].plot(epochs, clean, label="clean accuracy (the stop rule's)")
    if any(abs(a - b) > 1e-12 for a, b in zip(clean, series["d_accuracy"], strict=True)):
        axes[2].plot(epochs, series["d_accuracy"], label="with instance noise (trained on)")
    axes[2].axhline(0.5, color="grey", linestyle="--", linewidth=1)
    axes[2].set_ylim(0.0, 1.05)
    axes[2].set_title("discriminator accuracy")
    for ax in axes:
        ax.set_xlabel("epoch")
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    own_folder(path.parent)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path
