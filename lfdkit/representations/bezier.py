"""Bézier representation of demonstrations (paper eq. 12), for resampling and augmentation.

A single quadratic (eq. 12) cannot draw a '7', so each demonstration is fitted by least squares
as either

* ``quadratic``: a composite of ``n_segments`` quadratic Bézier segments (eq. 12 per segment),
  joined with C1 continuity (or only C0), parameterised by normalised time; or
* ``bernstein``: one Bézier curve of degree ``degree``.

The fit is penalised: ``lambda * |D c|^2`` is added to the squared residuals, with ``D`` the
second differences of the control points ``c`` (a P-spline penalty: it leaves straight lines at
uniform speed untouched and damps wiggles that the data do not support). With
``smoothing: gcv`` the penalty is chosen per class from the data, by generalised
cross-validation (Craven & Wahba 1979) pooled over the class's demonstrations: the ``lambda`` of
:data:`GCV_GRID` minimising ``RSS / N / (1 - trace(H) / n)^2``. Noisy demonstrations are then
smoothed as much as their noise needs, clean ones hardly at all; a number fixes ``lambda``
(relative to ``trace(B'B) / trace(D'D)``, so it does not depend on units or sample counts).

The fitted curves can be sampled at any rate, and :meth:`training_set` adds augmented copies:
the curve sampled along a random smooth monotone time warp ("different sampling rates"), with
optional mixing of two demonstrations' control points and control-point jitter. The copies
come in antithetic pairs (warp amplitudes ``+a``/``-a``, mixing weights ``w``/``1 - w``, jitter
``+e``/``-e``) and mixing partners go round the class, so the augmented copies' mean control
points are the demonstrations' and their mean warp is the identity: augmentation adds variety
without moving the class's mean shape or timing.

Channels (orientations, gripper, joints) are fitted the same way in their feature columns
(:class:`~lfdkit.channels.ChannelLayout`, unscaled: orientations by the log map about the set's
mean orientation), with the penalty chosen for the positions of their class; the copies warp
and mix them with the positions (jitter moves the positions only), and sampling maps them
back (unit quaternions, gripper in ``[0, 1]``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from lfdkit.budget import FLOAT64, check_memory
from lfdkit.channels import ChannelLayout
from lfdkit.errors import DataError
from lfdkit.registry import REPRESENTATIONS
from lfdkit.representations.base import Representation
from lfdkit.schema import Config, param
from lfdkit.types import Demonstration, DemoSet

#: Penalties tried by ``smoothing: gcv``, relative to ``trace(B'B) / trace(D'D)``.
GCV_GRID = np.concatenate([[0.0], np.logspace(-9, 1, 41)])


def bernstein_basis(t: np.ndarray, degree: int) -> np.ndarray:
    """``(len(t), degree + 1)`` Bernstein polynomials of ``degree`` at ``t`` in [0, 1]."""
    k = np.arange(degree + 1)
    from scipy.special import comb  # imported on use: scipy.special costs 0.3 s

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


def second_differences(n_controls: int) -> np.ndarray:
    """``(n_controls - 2, n_controls)`` rows ``c[k] - 2 c[k + 1] + c[k + 2]``."""
    rows = np.zeros((max(n_controls - 2, 0), n_controls))
    for k in range(n_controls - 2):
        rows[k, k : k + 3] = 1.0, -2.0, 1.0
    return rows


def _c1_constraints(n_segments: int) -> np.ndarray:
    """Rows ``M_{k-1} - 2 J_k + M_k = 0`` for every interior join (equal parameter spans)."""
    rows = np.zeros((n_segments - 1, 2 * n_segments + 1))
    for k in range(1, n_segments):
        rows[k - 1, 2 * k - 1], rows[k - 1, 2 * k], rows[k - 1, 2 * k + 1] = 1.0, -2.0, 1.0
    return rows


@dataclass(frozen=True)
class BezierConfig(Config):
    method: Literal["quadratic", "bernstein"] = param(
        "quadratic", "quadratic: a composite of quadratic segments; bernstein: one curve"
    )
    n_segments: int = param(24, "segments of the composite curve", ge=1)
    continuity: Literal[0, 1] = param(1, "1: C1 joins (tangent-continuous); 0: C0")
    degree: int = param(15, "degree of the single Bernstein curve", ge=1)
    n_points: int | None = param(
        None, "samples of the reconstructed demonstrations (null: as the input)", ge=2
    )
    n_augment: int = param(9, "augmented copies per demonstration in the training set", ge=0)
    time_warp: float = param(
        0.05, "strength of the random time warp of augmented copies", ge=0, lt=0.5
    )
    mix: bool = param(
        False,
        "augmented copies mix the control points of two demos of a class (off by default: two "
        "demos drawn along different paths mix into copies between the paths)",
    )
    jitter: float = param(0.0, "standard deviation of control-point noise, in input units", ge=0)
    smoothing: Literal["gcv"] | float = param(
        "gcv",
        "gcv: the penalty chosen per class by generalised cross-validation; or a fixed "
        "relative penalty lambda >= 0 (0: plain least squares)",
        ge=0,
        expected="'gcv' or a number >= 0",
    )

    def check(self) -> None:
        check_memory(
            FLOAT64
            * (self.n_points or 2)
            * (3 * self.n_segments + self.degree + 3 * (self.n_augment + 1)),
            "representation 'bezier'",
            "lower representation.n_points, n_segments, degree or n_augment",
        )


@REPRESENTATIONS.register("bezier", BezierConfig)
class BezierRepresentation(Representation):
    """Least-squares Bézier fit of every demonstration (parameters: :class:`BezierConfig`)."""

    config: BezierConfig

    def output_points(self, n_points: int) -> int:
        return self.config.n_points or n_points

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self.controls: list[np.ndarray] = []  # per demo: (n_controls, n_dims)
        #: Per demo, the control points of its channel columns (none without channels).
        self.channel_controls: list[np.ndarray] = []
        self.layout: ChannelLayout | None = None
        self.demos: DemoSet | None = None
        self.fit_rmse: list[float] = []
        #: The relative penalty used for each class (``str(label)``).
        self.penalties: dict[str, float] = {}

    @property
    def n_controls(self) -> int:
        return (
            2 * self.config.n_segments + 1
            if self.config.method == "quadratic"
            else self.config.degree + 1
        )

    def basis(self, t: np.ndarray) -> np.ndarray:
        if self.config.method == "quadratic":
            return quadratic_basis(t, self.config.n_segments)
        return bernstein_basis(t, self.config.degree)

    def fit(self, demos: DemoSet) -> BezierRepresentation:
        self.demos, self.penalties = demos, {}
        self.layout = ChannelLayout.of(demos, scaled=False)
        controls: list[np.ndarray | None] = [None] * len(demos)
        channel_controls: list[np.ndarray | None] = [None] * len(demos)
        for label in demos.labels:
            members = [i for i, d in enumerate(demos) if d.label == label]
            systems = [self._system(demos[i]) for i in members]
            penalty = self._choose_penalty(systems)
            self.penalties[str(label)] = penalty
            for i, system in zip(members, systems, strict=True):
                controls[i] = system.solve(penalty)
                if self.layout is not None:
                    features = self.layout.features(demos[i])
                    channel_controls[i] = system.with_values(features).solve(penalty)
        self.controls = [c for c in controls if c is not None]
        self.channel_controls = [c for c in channel_controls if c is not None]
        self.fit_rmse = []
        for demo, fitted in zip(demos, self.controls, strict=True):
            residual = self.basis(self._parameter(demo)) @ fitted - demo.positions
            self.fit_rmse.append(float(np.sqrt(np.mean(np.sum(residual**2, axis=1)))))
        return self

    @staticmethod
    def _parameter(demo: Demonstration) -> np.ndarray:
        return (demo.times - demo.times[0]) / (demo.times[-1] - demo.times[0])

    def _free_controls(self) -> np.ndarray:
        """``(n_controls, n_free)`` map from free parameters to control points: the null space
        of the C1 joins' constraints (the identity when there are none)."""
        if (
            self.config.method == "quadratic"
            and self.config.continuity == 1
            and self.config.n_segments > 1
        ):
            from scipy.linalg import null_space

            return null_space(_c1_constraints(self.config.n_segments))
        return np.eye(self.n_controls)

    def _system(self, demo: Demonstration) -> _PenalisedFit:
        """The penalised least-squares problem of one demonstration.

        Samples that leave a segment (or, for a high degree, a direction of the curve) without
        data make the unpenalised system rank-deficient: reported instead of fitted, since the
        free control points would only be set by the penalty. The fit is about the positions'
        mean: the basis sums to one and the constraints and penalty rows to zero, so this is
        the same curve, but its rounding no longer grows with the distance from the origin.
        """
        if demo.n_points < self.n_controls:
            raise DataError(
                f"representation 'bezier': {demo.source or 'a demonstration'} has "
                f"{demo.n_points} points, fewer than the {self.n_controls} control points; "
                "lower representation.n_segments (or degree) or resample to more points"
            )
        t = self._parameter(demo)
        free = self._free_controls()
        basis = self.basis(t) @ free
        if np.linalg.matrix_rank(basis) < basis.shape[1]:
            raise DataError(
                f"representation 'bezier': the fit of {demo.source or 'a demonstration'} is "
                f"under-determined: its samples leave part of the curve free (the largest "
                f"gap between samples is {100 * float(np.max(np.diff(t))):.0f}% of its "
                f"duration for {self.n_controls} control points); lower "
                "representation.n_segments (or degree) or resample the demonstration"
            )
        roughness = second_differences(self.n_controls) @ free
        return _PenalisedFit(basis, roughness, free, demo.positions)

    def _choose_penalty(self, systems: list[_PenalisedFit]) -> float:
        """The fixed ``smoothing``, or the GCV choice pooled over one class's ``systems``."""
        if self.config.smoothing != "gcv":
            return float(self.config.smoothing)
        n_samples = sum(s.n_observations for s in systems)
        if n_samples <= sum(s.n_parameters for s in systems) + 2:
            return 0.0  # no residual degrees of freedom to judge the noise by
        rss, trace = np.sum([s.rss_and_trace_grid(GCV_GRID) for s in systems], axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            scores = rss / n_samples / (1.0 - trace / n_samples) ** 2
        return float(GCV_GRID[int(np.nanargmin(scores))]) if np.any(np.isfinite(scores)) else 0.0

    def _sample(
        self,
        index: int,
        t: np.ndarray,
        controls: np.ndarray | None = None,
        channel_controls: np.ndarray | None = None,
    ) -> Demonstration:
        assert self.demos is not None
        demo = self.demos[index]
        controls = self.controls[index] if controls is None else controls
        # Samples are evenly spaced in time; a warped ``t`` changes the pace, not the duration.
        times = np.linspace(demo.times[0], demo.times[-1], len(t))
        basis = self.basis(t)
        if self.layout is None:
            return demo.with_positions(basis @ controls, times)
        if channel_controls is None:
            channel_controls = self.channel_controls[index]
        channels = self.layout.channels(basis @ channel_controls)
        return demo.replace(positions=basis @ controls, times=times, **channels)

    def reconstruct(self, n_points: int | None = None) -> DemoSet:
        if self.demos is None:
            raise RuntimeError("call fit() before reconstruct()")
        out = []
        for i, demo in enumerate(self.demos):
            n = n_points or self.config.n_points or demo.n_points
            out.append(self._sample(i, np.linspace(0.0, 1.0, n)))
        return self.demos.replace(out)

    def warp(self, amplitudes: np.ndarray, n_points: int) -> np.ndarray:
        """A smooth monotone map of [0, 1] onto itself with fixed ends, ``n_points`` samples:
        ``t + a0 sin(pi t) / pi + a1 sin(2 pi t) / (2 pi)`` (monotone for ``|a0| + |a1| < 1``;
        ``-amplitudes`` gives the mirror warp, and the pair's mean is the identity)."""
        t = np.linspace(0.0, 1.0, n_points)
        bumps = amplitudes[0] * np.sin(np.pi * t) / np.pi
        bumps += amplitudes[1] * np.sin(2 * np.pi * t) / (2 * np.pi)
        return np.clip(t + bumps, 0.0, 1.0)

    def training_set(self, rng: np.random.Generator) -> DemoSet:
        """The reconstructions, then ``n_augment`` copies of each in antithetic pairs (see the
        module doc): their mean control points and mean warp are the demonstrations'."""
        base = self.reconstruct()
        out = list(base)
        assert self.demos is not None
        labels = [d.label for d in self.demos]
        for i, demo in enumerate(base):
            peers = [j for j, label in enumerate(labels) if label == demo.label]
            rank = peers.index(i)
            for pair in range((self.config.n_augment + 1) // 2):
                partner_index = peers[(rank + 1 + pair) % len(peers)]
                partner = self.controls[partner_index]
                whole = (
                    2 * pair + 1 < self.config.n_augment
                )  # the last copy of an odd count is alone
                weight = rng.uniform(0.0, 1.0) if whole else 0.5
                amplitudes = self.config.time_warp * rng.uniform(-1.0, 1.0, 2) * whole
                noise = self.config.jitter * rng.standard_normal(partner.shape) * whole
                for sign in (1.0, -1.0)[: 1 + whole]:
                    controls = self.controls[i]
                    channel_controls = self.channel_controls[i] if self.layout else None
                    if self.config.mix:
                        w = weight if sign > 0 else 1.0 - weight
                        controls = w * controls + (1.0 - w) * partner
                        if channel_controls is not None:
                            partner_channels = self.channel_controls[partner_index]
                            channel_controls = w * channel_controls + (1 - w) * partner_channels
                    controls = controls + sign * noise
                    t = self.warp(sign * amplitudes, demo.n_points)
                    out.append(self._sample(i, t, controls, channel_controls))
        return base.replace(out, augmented=len(out) - len(base))

    def report(self) -> dict[str, Any]:
        if not self.fit_rmse:
            return {}
        return {
            "method": self.config.method,
            "n_controls": self.n_controls,
            "fit_rmse_mean": float(np.mean(self.fit_rmse)),
            "fit_rmse_max": float(np.max(self.fit_rmse)),
            "smoothing": self.config.smoothing,
            "penalties": dict(self.penalties),
        }


class _PenalisedFit:
    """``min_theta |B theta - y|^2 + lam |R theta|^2`` for one demonstration, about its mean.

    Args:
        basis: ``B`` ``(n_points, n_free)``, the curve's basis on the free parameters.
        roughness: ``R`` ``(n_rows, n_free)``, the penalised differences of the parameters.
        free: ``(n_controls, n_free)`` map from parameters to control points.
        positions: ``y`` ``(n_points, n_dims)``.
    """

    def __init__(
        self, basis: np.ndarray, roughness: np.ndarray, free: np.ndarray, positions: np.ndarray
    ) -> None:
        penalty = roughness.T @ roughness
        self.roughness_rows = roughness
        self.centre = positions.mean(axis=0)
        self.basis, self.free, self.positions = basis, free, positions - self.centre
        self.gram = basis.T @ basis
        # Relative penalties: lam is scaled so that it does not depend on units or sizes.
        scale = np.trace(self.gram) / max(float(np.trace(penalty)), 1e-300)
        self.penalty = scale * penalty
        self.roughness = np.sqrt(scale) * roughness
        self.rhs = basis.T @ self.positions
        #: Observed coordinates and fitted parameters, over all dims.
        self.n_observations = positions.size
        self.n_parameters = basis.shape[1] * positions.shape[1]

    def with_values(self, values: np.ndarray) -> _PenalisedFit:
        """The same fit (basis, penalty) of other values ``(n_points, k)`` at the samples."""
        return _PenalisedFit(self.basis, self.roughness_rows, self.free, values)

    def solve(self, lam: float) -> np.ndarray:
        """Control points ``(n_controls, n_dims)`` for the relative penalty ``lam``, from the
        stacked least-squares problem ``[B; sqrt(lam) R] theta = [y; 0]`` (the normal equations
        would square the condition number of high-degree bases)."""
        rows = np.vstack([self.basis, np.sqrt(lam) * self.roughness])
        target = np.vstack(
            [self.positions, np.zeros((len(self.roughness), self.positions.shape[1]))]
        )
        theta = np.linalg.lstsq(rows, target, rcond=None)[0]
        return self.free @ theta + self.centre

    def rss_and_trace_grid(self, lams: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`rss_and_trace` for every penalty in ``lams`` at once, from one
        eigendecomposition (Demmler-Reinsch): with ``G = L L^T`` and ``L^-1 P L^-T = U S U^T``,
        ``(G + lam P)^-1`` is diagonal in that basis, so each penalty costs ``O(p d)``.
        Falls back to one solve per penalty when the Gram matrix is not numerically positive
        definite."""
        try:
            lower = np.linalg.cholesky(self.gram)
        except np.linalg.LinAlgError:
            pairs = np.array([self.rss_and_trace(float(lam)) for lam in lams])
            return pairs[:, 0], pairs[:, 1]
        inverse = np.linalg.inv(lower)
        values, vectors = np.linalg.eigh(inverse @ self.penalty @ inverse.T)
        values = np.clip(values, 0.0, None)
        coefficients = vectors.T @ (inverse @ self.rhs)  # (p, d)
        to_theta = inverse.T @ vectors  # theta = to_theta @ (shrink * coefficients)
        shrink = 1.0 / (1.0 + np.asarray(lams)[:, None] * values[None, :])  # (k, p)
        # Residuals from the fitted curve itself, not ||y||^2 - ..., which cancels to rounding
        # noise when a curve is fitted almost exactly (and GCV would then pick at random).
        rss = np.array(
            [
                np.sum(
                    (self.basis @ (to_theta @ (row[:, None] * coefficients)) - self.positions) ** 2
                )
                for row in shrink
            ]
        )
        trace = shrink.sum(axis=1) * self.positions.shape[1]
        return rss, trace

    def rss_and_trace(self, lam: float) -> tuple[float, float]:
        """Residual sum of squares and the trace of the hat matrix, over all dims."""
        system = self.gram + lam * self.penalty
        theta = np.linalg.solve(system, self.rhs)
        rss = float(np.sum((self.basis @ theta - self.positions) ** 2))
        trace = float(np.trace(np.linalg.solve(system, self.gram)))
        return rss, trace * self.positions.shape[1]
