"""Figures of a run (matplotlib, Agg backend: no screen needed)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lfdkit.atomic import atomic_path, own_folder

if TYPE_CHECKING:
    from lfdkit.pipeline import RunResult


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


def _drawn(n_dims: int) -> int:
    """How many coordinates a path figure draws: 3 for 3-D data (a 3-D axes), else the first 2
    (N-D data, e.g. joint angles, is drawn in its first two coordinates; ``dimensions.png``
    shows every one)."""
    return 3 if n_dims == 3 else min(n_dims, 2)


def _line(ax, points: np.ndarray, **style) -> None:
    if points.shape[1] == 1:  # 1-D: the value over the sample index
        ax.plot(points[:, 0], **style)
        return
    ax.plot(*points[:, : _drawn(points.shape[1])].T, **style)


def _units(result: RunResult) -> str:
    units = str(result.metrics.get("units") or "")
    return f" [{units}]" if units else ""


def _title(result: RunResult) -> str:
    """``gan on '7'`` plus the generaliser, when there is one."""
    title = f"{result.metrics['learner']['name']} on {result.label!r}"
    generalisation = result.metrics.get("generalisation")
    if generalisation:
        title += f", generalised by {generalisation['name']}"
    return title


def _task_markers(ax, result: RunResult) -> None:
    """The task's new start (green), goal (red cross) and via-points (black diamonds)."""
    task = (result.metrics.get("generalisation") or {}).get("task")
    if not task:
        return
    start, goal = np.asarray(task["start"]), np.asarray(task["goal"])
    k = _drawn(len(start))
    if k < 2:
        return
    ax.scatter(*start[:k, None], color="tab:green", marker="o", s=60, zorder=6, label="new start")
    ax.scatter(*goal[:k, None], color="tab:red", marker="X", s=70, zorder=6, label="new goal")
    for i, via in enumerate(task.get("via_points") or []):
        via = np.asarray(via)
        ax.scatter(
            *via[:k, None],
            color="k",
            marker="D",
            s=40,
            zorder=6,
            label="via-points" if i == 0 else None,
        )


def plot_learned(result: RunResult, path: Path) -> None:
    """Demonstrations (grey), held-out references (black dotted), a few of the learner's
    samples when it draws them (orange), the learned trajectory (red) with its start and goal, the generalised one (blue) with the task's start, goal and
    via-points. A multi-class run shows the class that was generated, named in the title."""
    plt = pyplot()
    t = result.trajectories
    fig, ax = _axes(plt, t["generated"].shape[1])
    demos = t["demos"]
    if "demo_labels" in t and result.label is not None:
        demos = demos[t["demo_labels"] == str(result.label)]
    for i, demo in enumerate(demos):
        _line(ax, demo, color="0.6", lw=0.8, label="demonstrations" if i == 0 else None)
    if result.metrics.get("n_demos", {}).get("test"):
        for i, reference in enumerate(t["reference"]):
            label = "held-out demonstrations" if i == 0 else None
            _line(ax, reference, color="k", lw=0.9, ls=":", label=label)
    for i, sample in enumerate(t.get("samples", ())):
        _line(
            ax, sample, color="tab:orange", lw=0.8, alpha=0.7, label="samples" if i == 0 else None
        )
    generated = t["generated"]
    n_dims = generated.shape[1]
    _line(ax, generated, color="tab:red", lw=2.2, label="learned")
    if n_dims > 1:
        ends = generated[[0, -1], : _drawn(n_dims)]
        ax.scatter(*ends[:1].T, color="k", marker="o", s=30, zorder=5, label="start")
        ax.scatter(*ends[1:].T, color="k", marker="s", s=30, zorder=5, label="goal")
    if "generalised" in t:
        _line(ax, t["generalised"], color="tab:blue", lw=2.2, ls="--", label="generalised")
        _task_markers(ax, result)
    units = _units(result)
    title = _title(result)
    if n_dims in (2, 3):
        ax.set_xlabel(f"x{units}")
        ax.set_ylabel(f"y{units}")
        if n_dims == 3:
            ax.set_zlabel(f"z{units}")
    elif n_dims == 1:
        ax.set_xlabel("sample")
        ax.set_ylabel(f"dim 0{units}")
    else:
        ax.set_xlabel(f"dim 0{units}")
        ax.set_ylabel(f"dim 1{units}")
        title += f" (dims 0-1 of {n_dims}; dimensions.png shows each)"
    ax.set_title(title, fontsize=10)
    ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def plot_dimensions(result: RunResult, path: Path) -> None:
    """Each coordinate over normalised time (the paper's Fig. 6), with a legend and units."""
    plt = pyplot()
    t = result.trajectories
    n_dims = t["generated"].shape[1]
    fig, axes = plt.subplots(n_dims, 1, figsize=(7, 2.2 * n_dims + 0.6), sharex=True, squeeze=False)
    phase = np.linspace(0.0, 1.0, len(t["generated"]))
    demos = t["demos"]
    if "demo_labels" in t and result.label is not None:
        demos = demos[t["demo_labels"] == str(result.label)]
    units = _units(result)
    for k, ax in enumerate(axes[:, 0]):
        for i, demo in enumerate(demos):
            demo_phase = np.linspace(0.0, 1.0, len(demo))
            label = "demonstrations" if i == 0 else None
            ax.plot(demo_phase, demo[:, k], color="0.65", lw=0.8, label=label)
        ax.plot(phase, t["generated"][:, k], color="tab:red", lw=1.8, label="learned")
        ax.set_ylabel(("xyz"[k] if k < 3 else f"dim {k}") + units)
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[0, 0].set_title(f"{_title(result)}: each coordinate over time", fontsize=10)
    axes[-1, 0].set_xlabel("normalised time (0: start, 1: end)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


#: A clipped point is drawn when the clip moved it by more than this fraction of the data's
#: extent: the spikes the filter removed, not the many points it nudged within the noise.
VISIBLE_CLIP = 0.01


def _draw_preprocessing_3d(ax, result: RunResult) -> bool:
    """Raw 3D points, the outliers the first filter clipped and the fitted plane
    (``result.preprocessing``: ``clipped``, ``plane``), on a 3D ``ax``."""
    raw = result.raw
    if raw is None or raw.n_dims != 3:
        return False
    points = np.concatenate([d.positions for d in raw])
    ax.scatter(*points.T, s=1, color="0.5", alpha=0.5, label="raw points")
    clipped = result.preprocessing.get("clipped")
    moved = np.concatenate(clipped) if clipped else None
    if moved is not None and len(moved) == len(points):  # the filter saw the raw points
        threshold = VISIBLE_CLIP * float(np.max(np.ptp(points, axis=0)))
        mattered = moved > threshold
        small = int(np.count_nonzero((moved > 0) & ~mattered))
        label = f"clipped: {int(mattered.sum())} moved > {threshold:.2g} {raw.units}"
        if small:
            label += f" ({small} smaller clips not drawn)"
        ax.scatter(*points[mattered].T, s=14, color="tab:red", label=label)
    for axis, name in zip("xyz", ("x", "y", "z"), strict=True):
        getattr(ax, f"set_{axis}label")(f"{name} [{raw.units}]" if raw.units else name, fontsize=8)
    plane = result.preprocessing.get("plane")
    title = f"{len(raw)} raw 3D recordings"
    if plane is not None:
        centre, basis = plane["centre"], plane["basis"]
        coords = (points - centre) @ basis
        lo, hi = coords.min(0), coords.max(0)
        u, v = np.meshgrid(np.linspace(lo[0], hi[0], 2), np.linspace(lo[1], hi[1], 2))
        surface = centre + u[..., None] * basis[:, 0] + v[..., None] * basis[:, 1]
        ax.plot_surface(*np.moveaxis(surface, -1, 0), alpha=0.25, color="tab:blue")
        title = f"fitted plane, residual RMS {plane['residual_rms']:.3g} {raw.units}"
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=7)
    return True


def plot_preprocessing_3d(result: RunResult, path: Path) -> bool:
    """Raw 3D points, the clipped outliers and the fitted plane. False when not 3D."""
    plt = pyplot()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    if not _draw_preprocessing_3d(ax, result):
        plt.close(fig)
        return False
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return True


@dataclass(frozen=True)
class ViewFrame:
    """The 2-D frame every path figure of a run is drawn in (dataset units): 2-D data as it is,
    3-D data in its demonstrations' plane (:func:`lfdkit.task.plane_basis`) about their
    centre, so that ``overview.png`` and the robot's ``robot.png`` show the same path alike."""

    centre: np.ndarray
    basis: np.ndarray | None
    units: str = ""

    @property
    def names(self) -> tuple[str, str]:
        suffix = f" [{self.units}]" if self.units else ""
        axes = ("plane u", "plane v") if self.basis is not None else ("x", "y")
        return axes[0] + suffix, axes[1] + suffix

    def project(self, points: np.ndarray) -> np.ndarray:
        """``(n, d)`` dataset units -> ``(n, 2)`` in this frame."""
        points = np.asarray(points)
        if self.basis is None:
            return points[:, :2]
        return (points[:, : self.basis.shape[1]] - self.centre) @ self.basis.T


def view_frame(result: RunResult) -> ViewFrame:
    """The :class:`ViewFrame` of ``result``: from the demonstrations of its class."""
    from lfdkit.task import plane_basis

    t = result.trajectories
    demos = t["demos"]
    if "demo_labels" in t and result.label is not None:
        demos = demos[t["demo_labels"] == str(result.label)]
    points = np.concatenate(list(demos))
    units = str(result.metrics.get("units") or "")
    if points.shape[1] != 3:
        return ViewFrame(points.mean(axis=0), None, units)
    return ViewFrame(points.mean(axis=0), plane_basis(points), units)


def _empty(ax, text: str) -> None:
    """A panel for a stage the run skipped: its name, no axes (no fake 0-1 scale in mm)."""
    ax.axis("off")
    ax.text(
        0.5, 0.5, text, ha="center", va="center", fontsize=11, color="0.4", transform=ax.transAxes
    )


def plot_overview(result: RunResult, path: Path) -> None:
    """The whole run at a glance, four panels.

    1. the raw recordings (3D: with the outliers ``mad`` clipped and the ``svd_plane`` fit);
    2. the learned trajectory among the demonstrations;
    3. the generalised trajectory with the task's new start, goal and via-points;
    4. the path the robot executed over the commanded one.

    Panels 2-4 are in the dataset's units; 3D data is drawn in its demonstrations' plane.
    """
    plt = pyplot()
    t = result.trajectories
    fig = plt.figure(figsize=(13, 10))
    demos = t["demos"]
    if "demo_labels" in t and result.label is not None:
        demos = demos[t["demo_labels"] == str(result.label)]
    frame = view_frame(result)

    raw = result.raw
    assert raw is not None  # the run loaded its data in fit()
    raw_ax = fig.add_subplot(2, 2, 1, projection="3d" if raw.n_dims == 3 else None)
    if not _draw_preprocessing_3d(raw_ax, result):
        for i, demo in enumerate(raw):
            label = "raw demonstrations" if i == 0 else None
            raw_ax.plot(*demo.positions[:, :2].T, color="0.5", lw=0.8, label=label)
        raw_ax.set_title(f"{len(raw)} raw demonstrations", fontsize=10)
        raw_ax.set_aspect("equal", adjustable="datalim")
        raw_ax.legend(loc="best", fontsize=7)

    def planar(index: int, title: str):
        ax = fig.add_subplot(2, 2, index)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(frame.names[0])
        ax.set_ylabel(frame.names[1])
        ax.set_title(title, fontsize=10)
        return ax

    def draw(ax, points: np.ndarray, **style) -> None:
        ax.plot(*frame.project(points).T, **style)

    def mark(ax, point: np.ndarray, **style) -> None:
        ax.scatter(*frame.project(np.asarray(point)[None]).T, zorder=6, **style)

    reproduction = result.metrics.get("reproduction", {})
    score = ", ".join(f"{k} {reproduction[k]:.3g}" for k in ("dtw", "dca") if k in reproduction)
    learned_ax = planar(2, f"learned by {result.metrics['learner']['name']} ({score})")
    for i, demo in enumerate(demos):
        draw(learned_ax, demo, color="0.6", lw=0.8, label="demonstrations" if i == 0 else None)
    for i, sample in enumerate(t.get("samples", ())):
        label = f"sample() ({len(t['samples'])} draws)" if i == 0 else None
        draw(learned_ax, sample, color="tab:orange", lw=0.9, alpha=0.75, label=label)
    draw(learned_ax, t["generated"], color="tab:red", lw=2.0, label="learned (generate())")
    learned_ax.legend(loc="best", fontsize=7)

    generalisation = result.metrics.get("generalisation")
    if "generalised" in t and generalisation:
        general_ax = planar(
            3,
            f"generalised by {generalisation['name']} (Procrustes "
            f"{generalisation['procrustes']:.2g}, DCA {generalisation['dca']:.3f})",
        )
        draw(general_ax, t["generated"], color="tab:red", lw=1.0, alpha=0.5, label="learned")
        draw(general_ax, t["generalised"], color="tab:blue", lw=2.0, label="generalised")
        task = generalisation["task"]
        mark(general_ax, t["generated"][0], color="0.4", marker="o", s=30, label="old start")
        mark(general_ax, t["generated"][-1], color="0.4", marker="X", s=40, label="old goal")
        mark(general_ax, task["start"], color="tab:green", marker="o", s=60, label="new start")
        mark(general_ax, task["goal"], color="tab:red", marker="X", s=70, label="new goal")
        for i, via in enumerate(task.get("via_points") or []):
            label = "via-points" if i == 0 else None
            mark(general_ax, via, color="k", marker="D", s=40, label=label)
        general_ax.legend(loc="best", fontsize=7)
    else:
        _empty(fig.add_subplot(2, 2, 3), "no generaliser (generaliser=none)")

    robot = result.metrics.get("robot")
    commanded, executed = t.get("commanded_in_units"), t.get("executed_in_units")
    if commanded is not None and executed is not None and robot:
        robot_ax = planar(
            4,
            f"executed by {robot['name']} (tracking RMS {robot['tracking_rms_mm']:.2g} mm, "
            f"DCA to the demonstrations {robot.get('demo_dca', float('nan')):.3f})",
        )
        draw(robot_ax, commanded, color="k", lw=1.2, ls="--", label="commanded")
        draw(robot_ax, executed, color="tab:purple", lw=1.6, label="executed")
        goals = t.get("goals_in_units")
        if goals is not None:  # an online run: the goal moved while the robot drew
            draw(robot_ax, goals, color="tab:green", lw=1.2, label="moving goal")
            mark(robot_ax, goals[-1], color="tab:green", marker="X", s=60, label="final goal")
        robot_ax.legend(loc="best", fontsize=7)
    else:
        _empty(fig.add_subplot(2, 2, 4), "no robot (robot=none)")
    fig.suptitle(f"lfdkit run: {_title(result)}", fontsize=12)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)


def draw_all(result: RunResult, folder: Path, only_overview: bool = False) -> list[str]:
    """Draw every figure that applies, then those the run's plugins draw of their own
    (:meth:`lfdkit.plugin.Plugin.draw_figures`: the robot's, the GAN's losses); return their
    file names. ``only_overview``: ``overview.png`` alone (a multirun's jobs)."""
    own_folder(folder)
    made = []
    plot_overview(result, folder / "overview.png")
    made.append("overview.png")
    if only_overview:
        return made
    plot_learned(result, folder / "learned.png")
    made.append("learned.png")
    plot_dimensions(result, folder / "dimensions.png")
    made.append("dimensions.png")
    if plot_preprocessing_3d(result, folder / "preprocess_3d.png"):
        made.append("preprocess_3d.png")
    for plugin in result.plugins:
        made += [p.name for p in plugin.draw_figures(folder, result) if p.name not in made]
    made += sorted(p.name for p in folder.glob("*.png") if p.name not in made)
    return made
