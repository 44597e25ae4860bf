"""Built-in handwriting demonstrations: digits 0-9 and letters, drawn from stroke templates.

A class of :data:`STYLES` (``A_two_styles``) is drawn in several styles, alternating between
its demonstrations: one label, several paths (modes).

Each character is one continuous pen path given by key points in a unit box (x right, y up),
smoothed into a curve. Demonstrations add the variation people show between repetitions:
a small affine jitter (rotation, scale, shear, offset), time warping (slower through tight
bends, random modulation of the pace) and a smooth tremor. Optionally they are emitted as 3D
recordings in a tilted plane with sensor noise and sparse spike outliers, like the UR5
recordings of the paper, so the 3D preprocessing chain (``mad`` -> ``svd_plane``) has something
real to clean. Nothing is downloaded. Units: millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.budget import check_memory, trajectory_bytes
from lfdkit.datasets.base import Dataset, shape_names
from lfdkit.errors import ConfigError
from lfdkit.registry import DATASETS
from lfdkit.schema import Config, param
from lfdkit.types import Demonstration, DemoSet


def gaussian_filter1d(values: np.ndarray, sigma: float, **kwargs: object) -> np.ndarray:
    """scipy's ``gaussian_filter1d``, imported on first use (scipy.ndimage costs 0.1 s)."""
    from scipy.ndimage import gaussian_filter1d as smooth

    return smooth(values, sigma, **kwargs)  # type: ignore[arg-type]


#: Key points of each character's pen path in a unit box; the pen never lifts.
TEMPLATES: dict[str, tuple[tuple[float, float], ...]] = {
    "0": tuple(
        (0.5 + 0.42 * np.sin(a), 0.5 + 0.5 * np.cos(a)) for a in np.linspace(0, -1.9 * np.pi, 24)
    ),
    "1": ((0.25, 0.78), (0.55, 1.0), (0.55, 0.0)),
    "2": (
        (0.1, 0.75),
        (0.25, 0.95),
        (0.5, 1.0),
        (0.75, 0.95),
        (0.88, 0.75),
        (0.8, 0.55),
        (0.1, 0.0),
        (0.9, 0.0),
    ),
    "3": (
        (0.1, 0.9),
        (0.4, 1.0),
        (0.78, 0.92),
        (0.85, 0.72),
        (0.45, 0.55),
        (0.85, 0.4),
        (0.9, 0.15),
        (0.5, 0.0),
        (0.1, 0.1),
    ),
    "4": ((0.7, 0.0), (0.7, 1.0), (0.05, 0.3), (0.95, 0.3)),
    "5": (
        (0.85, 1.0),
        (0.2, 1.0),
        (0.15, 0.55),
        (0.5, 0.62),
        (0.85, 0.45),
        (0.85, 0.15),
        (0.5, 0.0),
        (0.1, 0.1),
    ),
    "6": (
        (0.8, 0.95),
        (0.45, 1.0),
        (0.15, 0.7),
        (0.1, 0.3),
        (0.3, 0.02),
        (0.65, 0.02),
        (0.85, 0.25),
        (0.7, 0.5),
        (0.35, 0.5),
        (0.12, 0.3),
    ),
    "7": ((0.05, 1.0), (0.95, 1.0), (0.35, 0.0)),
    "8": (
        (0.5, 1.0),
        (0.15, 0.85),
        (0.3, 0.6),
        (0.7, 0.4),
        (0.85, 0.15),
        (0.5, 0.0),
        (0.15, 0.15),
        (0.3, 0.4),
        (0.7, 0.6),
        (0.85, 0.85),
        (0.55, 1.0),
    ),
    "9": (
        (0.85, 0.75),
        (0.6, 1.0),
        (0.25, 0.95),
        (0.15, 0.7),
        (0.35, 0.5),
        (0.7, 0.55),
        (0.85, 0.75),
        (0.8, 0.3),
        (0.6, 0.0),
    ),
    "A": ((0.0, 0.0), (0.5, 1.0), (1.0, 0.0), (0.79, 0.42), (0.21, 0.42)),
    # The same letter begun at the other foot (mirrored pen path).
    "A_from_right": ((1.0, 0.0), (0.5, 1.0), (0.0, 0.0), (0.21, 0.42), (0.79, 0.42)),
    "C": ((0.9, 0.8), (0.6, 1.0), (0.25, 0.92), (0.05, 0.5), (0.25, 0.08), (0.6, 0.0), (0.9, 0.2)),
    "G": (
        (0.85, 0.8),
        (0.6, 1.0),
        (0.3, 0.95),
        (0.08, 0.65),
        (0.08, 0.3),
        (0.3, 0.02),
        (0.65, 0.02),
        (0.9, 0.25),
        (0.9, 0.45),
        (0.55, 0.45),
    ),
    "L": ((0.1, 1.0), (0.1, 0.0), (0.9, 0.0)),
    "N": ((0.1, 0.0), (0.1, 1.0), (0.9, 0.0), (0.9, 1.0)),
    "S": (
        (0.9, 0.85),
        (0.6, 1.0),
        (0.2, 0.9),
        (0.15, 0.65),
        (0.5, 0.5),
        (0.85, 0.35),
        (0.8, 0.08),
        (0.45, 0.0),
        (0.1, 0.15),
    ),
    "X": ((0.0, 0.0), (1.0, 1.0), (0.75, 1.12), (0.25, 1.12), (0.0, 1.0), (1.0, 0.0)),
    "Z": ((0.1, 1.0), (0.9, 1.0), (0.1, 0.0), (0.9, 0.0)),
}


#: Classes drawn in several styles: demonstration ``i`` follows style ``i % len(styles)``
#: (a class with several modes: paths far apart, whose mean nobody draws).
STYLES: dict[str, tuple[str, ...]] = {"A_two_styles": ("A", "A_from_right")}


def template(label: str, n_points: int = 1000, size_mm: float = 40.0) -> np.ndarray:
    """The smooth pen path of ``label``: ``(n_points, 2)`` millimetres, ``size_mm`` tall.

    Key points are joined by straight strokes, resampled by arc length and smoothed with a
    Gaussian of 2.5 % of the path length, which rounds corners the way a pen does.
    """
    label = str(label)
    if label not in TEMPLATES:
        raise ConfigError(f"handwriting has no character {label!r}; available: {sorted(TEMPLATES)}")
    keys = np.asarray(TEMPLATES[label], dtype=float)
    dense = _resample_polyline(keys, 4000)
    length = _arc_length(dense)[-1]
    sigma = 0.025 * 4000 * min(1.0, 3.0 / max(length, 1e-9))
    smooth = gaussian_filter1d(dense, sigma=sigma, axis=0, mode="nearest")
    smooth[0], smooth[-1] = dense[0], dense[-1]
    return _resample_polyline(smooth, n_points) * size_mm


def _arc_length(path: np.ndarray) -> np.ndarray:
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _resample_polyline(path: np.ndarray, n_points: int) -> np.ndarray:
    s = _arc_length(path)
    targets = np.linspace(0.0, s[-1], n_points)
    return np.stack([np.interp(targets, s, path[:, k]) for k in range(path.shape[1])], axis=1)


def _smooth_noise(rng: np.random.Generator, n: int, dims: int, correlation: int) -> np.ndarray:
    """Zero-mean noise of unit standard deviation, smooth over ``correlation`` samples."""
    raw = rng.standard_normal((n + 6 * correlation, dims))
    smooth = gaussian_filter1d(raw, sigma=correlation, axis=0)[
        3 * correlation : 3 * correlation + n
    ]
    return smooth / max(float(smooth.std()), 1e-12)


def vary(
    path: np.ndarray,
    rng: np.random.Generator,
    n_points: int = 1000,
    duration_s: float = 2.0,
    variation: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """One human-like repetition of ``path`` (``(m, 2)`` mm).

    Returns ``(positions (n_points, 2) mm, times (n_points,) s)``. ``variation`` scales every
    kind of variation (0: the template itself, uniformly timed by arc length).
    """
    size = float(np.ptp(path, axis=0).max()) or 1.0
    centre = path.mean(axis=0)
    angle = np.deg2rad(3.0) * variation * rng.standard_normal()
    scale = 1.0 + 0.04 * variation * rng.standard_normal(2)
    shear = 0.03 * variation * rng.standard_normal()
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    linear = rotation @ np.array([[scale[0], shear], [0.0, scale[1]]])
    offset = 0.025 * size * variation * rng.standard_normal(2)
    shaped = (path - centre) @ linear.T + centre + offset

    # Time warping: slower through tight bends, with a random smooth modulation of the pace.
    dense = _resample_polyline(shaped, 2000)
    s = _arc_length(dense)
    turn = np.abs(np.gradient(np.unwrap(np.arctan2(*np.gradient(dense, axis=0).T[::-1]))))
    bend = gaussian_filter1d(turn, 20) / (np.gradient(s) + 1e-12) * size
    pace = 1.0 / (1.0 + 0.15 * bend)
    pace *= np.exp(0.2 * variation * _smooth_noise(rng, len(s), 1, 150)[:, 0])
    ramp = np.minimum(1.0, np.minimum(s, s[-1] - s) / (0.05 * s[-1]) + 0.2)
    pace *= ramp
    elapsed = np.concatenate([[0.0], np.cumsum(np.diff(s) / (0.5 * (pace[1:] + pace[:-1])))])
    total = duration_s * (1.0 + 0.08 * variation * rng.standard_normal())
    elapsed *= max(total, 0.2 * duration_s) / elapsed[-1]
    times = np.linspace(0.0, elapsed[-1], n_points)
    along = np.interp(times, elapsed, s)
    positions = np.stack([np.interp(along, s, dense[:, k]) for k in range(2)], axis=1)

    tremor = 0.004 * size * variation * _smooth_noise(rng, n_points, 2, max(n_points // 100, 2))
    return positions + tremor, times


@dataclass(frozen=True)
class HandwritingConfig(Config):
    shape: str | int | list[str | int] = param(
        "7",
        "a character (digits 0-9, letters A C G L N S X Z, A_from_right), a class drawn in "
        "several styles ('A_two_styles': an A begun at either foot, alternating), or a list "
        "of them (several classes)",
    )
    n_demos: int = param(7, "demonstrations per character", ge=1)
    n_points: int = param(1000, "samples per demonstration", ge=10)
    size_mm: float = param(40.0, "character height", ge=1e-6, le=1e9, expected="in [1e-6, 1e9]")
    duration_s: float = param(2.0, "mean duration of one demonstration", gt=0)
    variation: float = param(1.0, "scale of the human-like variation (0: identical copies)", ge=0)
    as_3d: bool = param(
        False,
        "3D recordings in a tilted plane, with sensor noise and spikes (clean them with "
        "preprocess=robot3d; dataset=handwriting_3d is the preset)",
    )
    plane_tilt_deg: list[float] = param(
        (25.0, -15.0), "rotation of the drawing plane about x and about y"
    )
    plane_origin_mm: list[float] = param(
        (450.0, 0.0, 150.0), "where the character's origin lies in 3D"
    )
    sensor_noise_mm: float = param(0.15, "standard deviation of the sensor noise (3D only)", ge=0)
    spike_rate: float = param(0.005, "fraction of 3D samples replaced by a spike", ge=0, lt=0.5)
    spike_mm: float = param(12.0, "size of the spikes", ge=0)
    seed: int = param(0, "random seed; the same seed gives the same demonstrations")

    @property
    def shapes(self) -> list[str]:
        """The characters, one per class."""
        return shape_names(self.shape)

    def check(self) -> None:
        for s in self.shapes:
            if s not in TEMPLATES and s not in STYLES:
                from lfdkit.datasets.lasa import SHAPES

                hint = f" {s!r} is a LASA shape: add dataset=lasa." if s in SHAPES else ""
                self.fail(
                    f"shape {s!r} is not a built-in character; available: "
                    f"{sorted(TEMPLATES)}, and in several styles: {sorted(STYLES)}.{hint}"
                )
        check_memory(
            trajectory_bytes(self.n_points * self.n_demos * len(self.shapes)),
            "dataset 'handwriting'",
            "lower dataset.n_points or dataset.n_demos",
        )
        if len(self.plane_tilt_deg) != 2 or len(self.plane_origin_mm) != 3:
            self.fail("plane_tilt_deg needs 2 angles, plane_origin_mm 3 numbers")


@DATASETS.register("handwriting", HandwritingConfig)
class HandwritingDataset(Dataset):
    """Synthetic handwriting demonstrations of one or several characters (parameters:
    :class:`HandwritingConfig`)."""

    config: HandwritingConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self.shapes = self.config.shapes
        self._origin_mm = np.asarray(self.config.plane_origin_mm, dtype=float)

    def plane_rotation(self) -> np.ndarray:
        """``(3, 3)`` rotation taking the drawing plane's (x, y, normal) axes to the world."""
        from scipy.spatial.transform import Rotation

        return Rotation.from_euler("xy", self.config.plane_tilt_deg, degrees=True).as_matrix()

    def load(self) -> DemoSet:
        rng = np.random.default_rng(self.config.seed)
        # Separate stream for sensor noise: the same seed gives the same motions with or
        # without noise, so clean and noisy recordings can be compared point by point.
        noise_rng = np.random.default_rng([self.config.seed, 1])
        demos = []
        for shape in self.shapes:
            styles = STYLES.get(shape, (shape,))
            paths = [template(style, 2000, self.config.size_mm) for style in styles]
            for index in range(self.config.n_demos):
                path = paths[index % len(paths)]
                positions, times = vary(
                    path, rng, self.config.n_points, self.config.duration_s, self.config.variation
                )
                if self.config.as_3d:
                    positions = self._record_3d(positions, noise_rng)
                demos.append(
                    Demonstration(
                        positions, times, shape, "mm", source=f"handwriting:{shape}#{index}"
                    )
                )
        meta = {"dataset": "handwriting", "shapes": self.shapes, "as_3d": self.config.as_3d}
        if self.config.as_3d:
            meta["plane_normal"] = self.plane_rotation()[:, 2].tolist()
        return DemoSet(tuple(demos), "handwriting", meta)

    def _record_3d(self, positions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        flat = np.column_stack([positions, np.zeros(len(positions))])
        world = flat @ self.plane_rotation().T + self._origin_mm
        return corrupt(
            world, rng, self.config.sensor_noise_mm, self.config.spike_rate, self.config.spike_mm
        )


def corrupt(
    positions: np.ndarray,
    rng: np.random.Generator,
    noise_mm: float,
    spike_rate: float,
    spike_mm: float,
) -> np.ndarray:
    """``positions`` ``(n, 3)`` mm as a sensor reads them.

    White noise of ``noise_mm`` standard deviation on every coordinate, and a fraction
    ``spike_rate`` of the samples displaced in a random direction by ``spike_mm`` to twice that.
    """
    reading = positions + noise_mm * rng.standard_normal(positions.shape)
    n_spikes = rng.binomial(len(reading), spike_rate)
    if n_spikes:
        where = rng.choice(len(reading), size=n_spikes, replace=False)
        direction = rng.standard_normal((n_spikes, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        reading[where] += spike_mm * (1.0 + rng.random((n_spikes, 1))) * direction
    return reading
