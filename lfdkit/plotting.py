"""Figures of a run (matplotlib, Agg backend: no screen needed)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lfdkit.atomic import atomic_path

if TYPE_CHECKING:
    from lfdkit.pipeline import Pipeline, RunResult


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no screen), with text drawn as given: file
    names, labels and units come from the user, and mathtext would read ``$...$`` in them as
    formulas (and fail on a broken one). Every lfdkit figure is drawn through this."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["text.parse_math"] = False
    matplotlib.rcParams["text.usetex"] = False
    import matplotlib.pyplot as plt

    return plt


def _axes(plt, n_dims: int):
    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d" if n_dims == 3 else None)
    if n_dims == 2:
        ax.set_aspect("equal", adjustable="datalim")
    return fig, ax


def _line(ax, points: np.ndarray, **style) -> None:
    ax.plot(*points[:, :3].T, **style)


def plot_learned(result: RunResult, path: Path) -> None:
    """Demonstrations (grey), the learned trajectory (red), the generalised one (blue)."""
    plt = pyplot()
    t = result.trajectories
    fig, ax = _axes(plt, t["generated"].shape[1])
    for i, demo in enumerate(t["demos"]):
        _line(ax, demo, color="0.6", lw=0.8, label="demonstrations" if i == 0 else None)
    _line(ax, t["generated"], color="tab:red", lw=2.2, label="learned")
    if "generalised" in t:
        g = t["generalised"]
        _line(ax, g, color="tab:blue", lw=2.2, ls="--", label="generalised")
        ax.scatter(*g[[0, -1], :3].T, color="tab:blue", marker="o", s=40, zorder=5)
    start = t["generated"][0]
    ax.scatter(*start[:3, None], color="k", marker="o", s=30, zorder=5, label="start")
    units = result.metrics.get("units", "")
    ax.set_xlabel(f"x [{units}]")
    ax.set_ylabel(f"y [{units}]")
    ax.set_title(f"{result.metrics['learner']['name']} on {result.label!r}")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def plot_dimensions(result: RunResult, path: Path) -> None:
    """Each coordinate over normalised time (the paper's Fig. 6)."""
    plt = pyplot()
    t = result.trajectories
    n_dims = t["generated"].shape[1]
    fig, axes = plt.subplots(n_dims, 1, figsize=(7, 2.2 * n_dims), sharex=True, squeeze=False)
    phase = np.linspace(0.0, 1.0, len(t["generated"]))
    for k, ax in enumerate(axes[:, 0]):
        for demo in t["demos"]:
            ax.plot(phase, demo[:, k], color="0.65", lw=0.8)
        ax.plot(phase, t["generated"][:, k], color="tab:red", lw=1.8)
        ax.set_ylabel("xyz"[k] if k < 3 else f"dim {k}")
    axes[-1, 0].set_xlabel("normalised time")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def plot_preprocessing_3d(pipeline: Pipeline, path: Path) -> bool:
    """Raw 3D points, the clipped outliers and the fitted plane. False when not 3D."""
    raw = getattr(pipeline, "train_raw", None)
    if raw is None or raw.n_dims != 3:
        return False
    plt = pyplot()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    points = np.concatenate([d.positions for d in raw])
    ax.scatter(*points.T, s=1, color="0.5", alpha=0.5, label="raw points")
    from lfdkit.filters.mad import MadFilter
    from lfdkit.filters.svd_plane import SvdPlaneFilter

    mad = pipeline.chain.find("mad")
    mask = (
        np.concatenate(mad.clipped_masks)
        if isinstance(mad, MadFilter) and mad.clipped_masks
        else None
    )
    if mask is not None and len(mask) == len(points):  # mad saw the raw points (first step)
        ax.scatter(*points[mask].T, s=6, color="tab:red", label=f"clipped ({int(mask.sum())})")
    plane = pipeline.chain.find("svd_plane")
    if isinstance(plane, SvdPlaneFilter):
        coords = (points - plane.centre) @ plane.basis
        lo, hi = coords.min(0), coords.max(0)
        u, v = np.meshgrid(np.linspace(lo[0], hi[0], 2), np.linspace(lo[1], hi[1], 2))
        surface = plane.centre + u[..., None] * plane.basis[:, 0] + v[..., None] * plane.basis[:, 1]
        ax.plot_surface(*np.moveaxis(surface, -1, 0), alpha=0.25, color="tab:blue")
        ax.set_title(f"fitted plane, residual RMS {plane.residual_rms:.3g} {raw.units}")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return True


def draw_all(pipeline: Pipeline, result: RunResult, folder: Path) -> list[str]:
    """Draw every figure that applies; return their file names."""
    folder.mkdir(parents=True, exist_ok=True)
    made = []
    plot_learned(result, folder / "learned.png")
    made.append("learned.png")
    plot_dimensions(result, folder / "dimensions.png")
    made.append("dimensions.png")
    if plot_preprocessing_3d(pipeline, folder / "preprocess_3d.png"):
        made.append("preprocess_3d.png")
    robot_plot = getattr(pipeline.robot, "plot", None)
    execution = getattr(pipeline, "execution", None)
    if robot_plot is not None and execution is not None:
        made += [p.name for p in robot_plot(execution, folder / "robot.png")]
    made += sorted(p.name for p in folder.glob("*.png") if p.name not in made)
    return made
