"""Bézier representation of demonstrations (paper eq. 12), for resampling and augmentation.

A single quadratic (eq. 12) cannot draw a '7', so each demonstration is fitted by least squares
as either

* ``quadratic``: a composite of ``n_segments`` quadratic Bézier segments (eq. 12 per segment),
  joined with C1 continuity (or only C0), parameterised by normalised time; or
* ``bernstein``: one Bézier curve of degree ``degree``.

The fitted curves can be sampled at any rate, and :meth:`training_set` adds augmented copies:
the curve sampled along a random smooth monotone time warp ("different sampling rates"), with
optional mixing of two demonstrations' control points and control-point jitter.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from scipy.special import comb

from lfdkit.budget import FLOAT64, check_memory
from lfdkit.errors import ConfigError, DataError
from lfdkit.registry import REPRESENTATIONS
from lfdkit.representations.base import Representation
from lfdkit.types import Demonstration, DemoSet


def bernstein_basis(t: np.ndarray, degree: int) -> np.ndarray:
    """``(len(t), degree + 1)`` Bernstein polynomials of ``degree`` at ``t`` in [0, 1]."""
    k = np.arange(degree + 1)
    return comb(degree, k) * t[:, None] ** k * (1.0 - t[:, None]) ** (degree - k)


def quadratic_basis(t: np.ndarray, n_segments: int) -> np.ndarray:
    """``(len(t), 2 * n_segments + 1)`` basis of a composite quadratic Bézier curve.

    Control points are ordered ``J0, M0, J1, M1, ..., J_K``: segment ``k`` runs from join
    ``J_k`` through middle control ``M_k`` to ``J_{k+1}`` (eq. 12 on its local parameter).
    """
    scaled = np.clip(t, 0.0, 1.0) * n_segments
    segment = np.minimum(scaled.astype(int), n_segments - 1)
    local = scaled - segment
    basis = np.zeros((len(t), 2 * n_segments + 1))
    rows = np.arange(len(t))
    basis[rows, 2 * segment] = (1 - local) ** 2
    basis[rows, 2 * segment + 1] = 2 * local * (1 - local)
    basis[rows, 2 * segment + 2] = local**2
    return basis


def _c1_constraints(n_segments: int) -> np.ndarray:
    """Rows ``M_{k-1} - 2 J_k + M_k = 0`` for every interior join (equal parameter spans)."""
    rows = np.zeros((n_segments - 1, 2 * n_segments + 1))
    for k in range(1, n_segments):
        rows[k - 1, 2 * k - 1], rows[k - 1, 2 * k], rows[k - 1, 2 * k + 1] = 1.0, -2.0, 1.0
    return rows


@REPRESENTATIONS.register("bezier")
class BezierRepresentation(Representation):
    """Least-squares Bézier fit of every demonstration.

    Args:
        method: ``quadratic`` (composite of quadratic segments) or ``bernstein`` (one curve).
        n_segments: segments of the composite curve.
        continuity: 1 for C1 joins (tangent-continuous), 0 for C0.
        degree: degree of the single Bernstein curve.
        n_points: samples of the reconstructed demonstrations (``None``: as the input).
        n_augment: augmented copies per demonstration in :meth:`training_set`.
        time_warp: strength of the random time warp of augmented copies (0..0.5).
        mix: mix control points of two random demonstrations of the same class.
        jitter: standard deviation of control-point noise, in input units.
    """

    def __init__(
        self,
        method: Literal["quadratic", "bernstein"] = "quadratic",
        n_segments: int = 24,
        continuity: Literal[0, 1] = 1,
        degree: int = 15,
        n_points: int | None = None,
        n_augment: int = 9,
        time_warp: float = 0.15,
        mix: bool = True,
        jitter: float = 0.0,
    ) -> None:
        if n_segments < 1 or degree < 1:
            raise ConfigError("representation 'bezier': n_segments and degree must be >= 1")
        if not 0.0 <= time_warp < 0.5:
            raise ConfigError(
                f"representation 'bezier': time_warp must be in [0, 0.5), got {time_warp}"
            )
        if n_augment < 0 or jitter < 0:
            raise ConfigError("representation 'bezier': n_augment and jitter must be >= 0")
        check_memory(
            FLOAT64 * (n_points or 2) * (3 * n_segments + degree + 3 * (n_augment + 1)),
            "representation 'bezier'",
            "lower representation.n_points, n_segments, degree or n_augment",
        )
        self.method, self.n_segments, self.continuity, self.degree = (
            method,
            n_segments,
            continuity,
            degree,
        )
        self.n_points, self.n_augment, self.time_warp = n_points, n_augment, time_warp
        self.mix, self.jitter = mix, jitter
        self.controls: list[np.ndarray] = []  # per demo: (n_controls, n_dims)
        self.demos: DemoSet | None = None
        self.fit_rmse: list[float] = []

    @property
    def n_controls(self) -> int:
        return 2 * self.n_segments + 1 if self.method == "quadratic" else self.degree + 1

    def basis(self, t: np.ndarray) -> np.ndarray:
        if self.method == "quadratic":
            return quadratic_basis(t, self.n_segments)
        return bernstein_basis(t, self.degree)

    def fit(self, demos: DemoSet) -> BezierRepresentation:
        self.demos, self.controls, self.fit_rmse = demos, [], []
        for demo in demos:
            if demo.n_points < self.n_controls:
                raise DataError(
                    f"representation 'bezier': {demo.source or 'a demonstration'} has "
                    f"{demo.n_points} points, fewer than the {self.n_controls} control points; "
                    "lower representation.n_segments (or degree) or resample to more points"
                )
            t = self._parameter(demo)
            controls, determined = self._solve(self.basis(t), demo.positions)
            if not determined:
                raise DataError(
                    f"representation 'bezier': the fit of {demo.source or 'a demonstration'} is "
                    f"under-determined: its samples leave part of the curve free (the largest "
                    f"gap between samples is {100 * float(np.max(np.diff(t))):.0f}% of its "
                    f"duration for {self.n_controls} control points); lower "
                    "representation.n_segments (or degree) or resample the demonstration"
                )
            self.controls.append(controls)
            residual = self.basis(t) @ controls - demo.positions
            self.fit_rmse.append(float(np.sqrt(np.mean(np.sum(residual**2, axis=1)))))
        return self

    @staticmethod
    def _parameter(demo: Demonstration) -> np.ndarray:
        return (demo.times - demo.times[0]) / (demo.times[-1] - demo.times[0])

    def _solve(self, basis: np.ndarray, positions: np.ndarray) -> tuple[np.ndarray, bool]:
        """Least-squares control points ``(n_controls, n_dims)`` and whether they are unique.

        Samples that leave a segment (or, for a high degree, a direction of the curve) without
        data make the system rank-deficient; its minimum-norm solution would pull the free
        control points towards the origin of the coordinates, so it is reported instead. The
        fit is about the positions' mean: the basis sums to one and the C1 rows to zero, so
        this is the same curve, but its rounding no longer grows with the distance from the
        origin.
        """
        centre = positions.mean(axis=0)
        positions = positions - centre
        if self.method == "quadratic" and self.continuity == 1 and self.n_segments > 1:
            constraints = _c1_constraints(self.n_segments)
            n, m = basis.shape[1], constraints.shape[0]
            kkt = np.zeros((n + m, n + m))
            kkt[:n, :n] = basis.T @ basis
            kkt[:n, n:], kkt[n:, :n] = constraints.T, constraints
            rhs = np.vstack([basis.T @ positions, np.zeros((m, positions.shape[1]))])
            solution, _, rank, _ = np.linalg.lstsq(kkt, rhs, rcond=None)
            return solution[:n] + centre, rank == n + m
        solution, _, rank, _ = np.linalg.lstsq(basis, positions, rcond=None)
        return solution + centre, rank == basis.shape[1]

    def _sample(
        self, index: int, t: np.ndarray, controls: np.ndarray | None = None
    ) -> Demonstration:
        assert self.demos is not None
        demo = self.demos[index]
        controls = self.controls[index] if controls is None else controls
        # Samples are evenly spaced in time; a warped ``t`` changes the pace, not the duration.
        times = np.linspace(demo.times[0], demo.times[-1], len(t))
        return demo.with_positions(self.basis(t) @ controls, times)

    def reconstruct(self, n_points: int | None = None) -> DemoSet:
        if self.demos is None:
            raise RuntimeError("call fit() before reconstruct()")
        out = []
        for i, demo in enumerate(self.demos):
            n = n_points or self.n_points or demo.n_points
            out.append(self._sample(i, np.linspace(0.0, 1.0, n)))
        return self.demos.replace(out)

    def warp(self, rng: np.random.Generator, n_points: int) -> np.ndarray:
        """A random smooth monotone map of [0, 1] onto itself with fixed ends."""
        t = np.linspace(0.0, 1.0, n_points)
        amplitude = self.time_warp * rng.uniform(-1.0, 1.0, 2)
        bumps = amplitude[0] * np.sin(np.pi * t) / np.pi + amplitude[1] * np.sin(2 * np.pi * t) / (
            2 * np.pi
        )
        return np.clip(t + bumps, 0.0, 1.0)

    def training_set(self, rng: np.random.Generator) -> DemoSet:
        base = self.reconstruct()
        out = list(base)
        assert self.demos is not None
        labels = [d.label for d in self.demos]
        for i, demo in enumerate(base):
            peers = [j for j, label in enumerate(labels) if label == demo.label]
            for _ in range(self.n_augment):
                controls = self.controls[i]
                if self.mix and len(peers) > 1:
                    other = self.controls[int(rng.choice(peers))]
                    weight = rng.uniform(0.0, 1.0)
                    controls = weight * controls + (1.0 - weight) * other
                if self.jitter:
                    controls = controls + self.jitter * rng.standard_normal(controls.shape)
                out.append(self._sample(i, self.warp(rng, demo.n_points), controls))
        return base.replace(out, augmented=len(out) - len(base))

    def report(self) -> dict[str, Any]:
        if not self.fit_rmse:
            return {}
        return {
            "method": self.method,
            "n_controls": self.n_controls,
            "fit_rmse_mean": float(np.mean(self.fit_rmse)),
            "fit_rmse_max": float(np.max(self.fit_rmse)),
        }
