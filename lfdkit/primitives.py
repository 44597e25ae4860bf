"""Thin helpers over ``movement_primitives`` (DMP, ProMP), shared by learners and generalisers.

The library is imported inside each function: it takes a quarter of a second and is an
optional extra (``pip install 'lfdkit[baselines]'``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.errors import ConfigError
from lfdkit.schema import Config, param

LIBRARY = "movement_primitives"


def import_library(module: str) -> Any:
    """``movement_primitives.<module>``, or a ConfigError saying how to install it."""
    import importlib

    try:
        return importlib.import_module(f"movement_primitives.{module}")
    except ImportError as err:
        raise ConfigError(
            "the DMP and ProMP baselines need movement-primitives and pytransform3d: "
            "pip install 'lfdkit[baselines]'"
        ) from err


@dataclass(frozen=True)
class DmpConfig(Config):
    """The DMP's parameters, shared by the ``dmp`` learner and generaliser."""

    n_weights_per_dim: int = param(
        30, "radial basis functions of the forcing term per dimension", ge=2
    )
    alpha_y: float = param(25.0, "gain of the transformation system", gt=0)
    beta_y: float = param(6.25, "second gain; alpha_y / 4 is critically damped", gt=0)
    regularization: float = param(
        0.0, "ridge coefficient of the weight regression (0: least squares)", ge=0
    )


@dataclass(frozen=True)
class PrompConfig(Config):
    """The ProMP's parameters, shared by the ``promp`` learner and generaliser."""

    n_weights_per_dim: int = param(30, "radial basis functions per dimension", ge=2)
    regularization: float = param(
        1e-8, "ridge coefficient of the per-demonstration weight regressions", ge=0
    )


def dmp_weights(
    times: np.ndarray,
    positions: np.ndarray,
    n_weights_per_dim: int,
    alpha_y: float,
    beta_y: float,
    regularization: float,
    smooth_scaling: bool = False,
) -> np.ndarray:
    """Forcing-term weights ``(n_dims, n_weights_per_dim)`` of a discrete DMP (paper eq. 1).

    Args:
        times: ``(n_points,)`` seconds.
        positions: ``(n_points, n_dims)`` demonstration.
    """
    times = times - times[0]
    dmp = _dmp(
        positions.shape[1], float(times[-1]), n_weights_per_dim, alpha_y, beta_y, smooth_scaling
    )
    dmp.imitate(times, positions, regularization_coefficient=regularization)
    return dmp.forcing_term.weights_.copy()


def dmp_rollout(
    weights: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    times: np.ndarray,
    alpha_y: float,
    beta_y: float,
    smooth_scaling: bool = False,
) -> np.ndarray:
    """Integrate the DMP open loop from ``start`` to ``goal``.

    Args:
        weights: ``(n_dims, n_weights_per_dim)`` from :func:`dmp_weights`.
        times: ``(n_points,)`` seconds, increasing; the duration is ``times[-1] - times[0]``.

    Returns:
        ``(n_points, n_dims)`` positions at ``times``.
    """
    times = times - times[0]
    duration = float(times[-1])
    # Integration steps of their own (at least the library's default step for alpha_y = 25):
    # a step as long as the gap between a few samples makes the integration unstable (a 2-point
    # trajectory ended thousands of times its size away).
    n_steps = max(len(times) - 1, math.ceil(4 * (alpha_y + beta_y)))
    dmp = DmpStepper(
        weights, start, goal, duration, duration / n_steps, alpha_y, beta_y, smooth_scaling
    ).dmp
    # open_loop samples arange(0, T + dt, dt) (n_points or n_points + 1 instants): interpolate.
    integration_times, positions = dmp.open_loop()
    return np.stack(
        [np.interp(times, integration_times, positions[:, k]) for k in range(len(weights))], 1
    )


def _dmp(
    n_dims: int,
    duration: float,
    n_weights_per_dim: int,
    alpha_y: float,
    beta_y: float,
    smooth_scaling: bool = False,
    dt: float = 0.01,
) -> Any:
    """An empty ``movement_primitives.dmp.DMP`` lasting ``duration`` s, stepping ``dt`` s."""
    return import_library("dmp").DMP(
        n_dims,
        execution_time=duration,
        dt=dt,
        n_weights_per_dim=n_weights_per_dim,
        smooth_scaling=smooth_scaling,
        alpha_y=alpha_y,
        beta_y=beta_y,
    )


class DmpStepper:
    """A DMP with given weights, integrated one step at a time with its goal set anew before
    each step (online use), or open loop through :attr:`dmp` (:func:`dmp_rollout`).

    Args:
        weights: ``(n_dims, n_weights_per_dim)`` from :func:`dmp_weights`.
        start, goal: ``(n_dims,)``, where it starts and its first goal.
        duration: seconds from start to goal; ``dt``: seconds a step.
        alpha_y, beta_y, smooth_scaling: as the weights were fitted with.
    """

    def __init__(
        self,
        weights: np.ndarray,
        start: np.ndarray,
        goal: np.ndarray,
        duration: float,
        dt: float,
        alpha_y: float,
        beta_y: float,
        smooth_scaling: bool = False,
    ) -> None:
        n_dims, n_weights_per_dim = weights.shape
        self.dmp = _dmp(n_dims, duration, n_weights_per_dim, alpha_y, beta_y, smooth_scaling, dt)
        self.dmp.forcing_term.weights_[:, :] = weights
        self.dmp.configure(start_y=np.array(start, float), goal_y=np.array(goal, float))
        self.position = np.array(start, float)
        self.velocity = np.zeros(len(self.position))

    @property
    def dt(self) -> float:
        """Seconds a step."""
        return float(self.dmp.dt_)

    def step(self, goal: np.ndarray) -> np.ndarray:
        """One step towards ``goal`` ``(n_dims,)``; returns the new position (a copy)."""
        self.dmp.configure(goal_y=np.array(goal, float))
        self.position, self.velocity = self.dmp.step(self.position, self.velocity)
        return self.position.copy()

    def rollout(self, n_steps: int) -> np.ndarray:
        """``(n_steps + 1, n_dims)``: the position and the next ``n_steps`` steps for the goal
        as it is; the DMP is left as it was."""
        dmp = self.dmp
        saved = (dmp.t, dmp.last_t, dmp.initialized, dmp.current_y.copy(), dmp.current_yd.copy())
        position, velocity, ahead = self.position, self.velocity, [self.position]
        for _ in range(n_steps):
            position, velocity = dmp.step(position, velocity)
            ahead.append(position)
        dmp.t, dmp.last_t, dmp.initialized, dmp.current_y, dmp.current_yd = saved
        return np.array(ahead)


def promp(n_dims: int, n_weights_per_dim: int) -> Any:
    """An empty ``movement_primitives.promp.ProMP``."""
    return import_library("promp").ProMP(n_dims, n_weights_per_dim)


def phases(times: np.ndarray) -> np.ndarray:
    """``times`` rescaled to ``[0, 1]`` (a fresh array: the library rescales its input in place)."""
    return (times - times[0]) / (times[-1] - times[0])


def promp_weights(
    times: np.ndarray, positions: np.ndarray, n_weights_per_dim: int, regularization: float
) -> np.ndarray:
    """ProMP weights ``(n_dims * n_weights_per_dim,)`` of one trajectory (ridge regression).

    Args:
        times: ``(n_points,)`` seconds (only their normalised phase matters).
        positions: ``(n_points, n_dims)``.
    """
    model = promp(positions.shape[1], n_weights_per_dim)
    return model.weights(phases(times), positions, lmbda=regularization)


def promp_weight_distribution(
    trajectories: Sequence[tuple[np.ndarray, np.ndarray]],
    n_weights_per_dim: int,
    regularization: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Mean ``(n_dims * n_weights_per_dim,)`` and covariance of the trajectories' weights.

    Args:
        trajectories: ``(times, positions)`` pairs as for :func:`promp_weights`.

    Returns:
        The weights' mean and (unbiased) covariance; zero covariance for one trajectory.
    """
    weights = np.stack(
        [promp_weights(t, p, n_weights_per_dim, regularization) for t, p in trajectories]
    )
    mean = weights.mean(axis=0)
    centred = weights - mean
    return mean, centred.T @ centred / max(len(weights) - 1, 1)


def promp_mean(weight_mean: np.ndarray, n_dims: int, at_phases: np.ndarray) -> np.ndarray:
    """The ``(len(at_phases), n_dims)`` trajectory of the weights at phases in ``[0, 1]``."""
    model = promp(n_dims, len(weight_mean) // n_dims)
    return model.trajectory_from_weights(np.array(at_phases, dtype=float), weight_mean)


def promp_samples(
    weight_mean: np.ndarray,
    weight_cov: np.ndarray,
    n_dims: int,
    at_phases: np.ndarray,
    n: int,
    seed: int,
) -> np.ndarray:
    """``(n, len(at_phases), n_dims)`` trajectories of weights drawn from the distribution."""
    model = promp(n_dims, len(weight_mean) // n_dims).from_weight_distribution(
        weight_mean, weight_cov
    )
    rng = np.random.RandomState(seed)  # the library's sampler takes a legacy RandomState
    return model.sample_trajectories(np.array(at_phases, dtype=float), n, rng)


def promp_condition(
    weight_mean: np.ndarray,
    weight_cov: np.ndarray,
    n_dims: int,
    at_phases: np.ndarray,
    points: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Condition the weight distribution on passing through ``points`` at ``at_phases``.

    Args:
        at_phases: ``(k,)`` normalised times in ``[0, 1]``.
        points: ``(k, n_dims)`` positions, exactly (no observation noise).

    Returns:
        The conditioned weight mean and covariance.
    """
    promp_module = import_library("promp")
    model = promp(n_dims, len(weight_mean) // n_dims).from_weight_distribution(
        weight_mean, weight_cov
    )
    model = promp_module.via_points(model, np.asarray(at_phases, float), np.asarray(points, float))
    return model.weight_mean, model.weight_cov


def _cartesian_dmp(
    duration: float, dt: float, n_weights_per_dim: int, alpha_y: float, beta_y: float
) -> Any:
    """An empty ``movement_primitives.dmp.CartesianDMP`` lasting ``duration`` s."""
    return import_library("dmp").CartesianDMP(
        execution_time=duration,
        dt=dt,
        n_weights_per_dim=n_weights_per_dim,
        alpha_y=alpha_y,
        beta_y=beta_y,
    )


def _wxyz(poses: np.ndarray) -> np.ndarray:
    """``(n, 7)`` poses ``[x, y, z, qx, qy, qz, qw]`` in pytransform3d's ``[x, y, z, qw, qx,
    qy, qz]``."""
    return np.concatenate([poses[..., :3], poses[..., [6, 3, 4, 5]]], axis=-1)


def cartesian_dmp_weights(
    times: np.ndarray,
    poses: np.ndarray,
    n_weights_per_dim: int,
    alpha_y: float,
    beta_y: float,
    regularization: float,
) -> np.ndarray:
    """Forcing-term weights ``(6 * n_weights_per_dim,)`` of a Cartesian DMP (position and
    quaternion, Ude et al. 2014: ``movement_primitives``' ``CartesianDMP``).

    Args:
        times: ``(n_points,)`` seconds.
        poses: ``(n_points, 7)`` positions and unit quaternions xyzw, sign-continuous.
    """
    times = times - times[0]
    dmp = _cartesian_dmp(
        float(times[-1]), float(np.min(np.diff(times))), n_weights_per_dim, alpha_y, beta_y
    )
    dmp.imitate(times, _wxyz(poses), regularization_coefficient=regularization)
    return np.asarray(dmp.get_weights(), dtype=float).copy()


def cartesian_dmp_rollout(
    weights: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    times: np.ndarray,
    n_weights_per_dim: int,
    alpha_y: float,
    beta_y: float,
) -> np.ndarray:
    """Integrate the Cartesian DMP open loop from the pose ``start`` to ``goal`` (each
    ``(7,)``, position and quaternion xyzw).

    Returns:
        ``(n_points, 7)`` poses at ``times`` (positions linearly, quaternions by slerp between
        the integration steps; unit, sign-continuous).
    """
    from lfdkit.channels import slerp

    times = times - times[0]
    duration = float(times[-1])
    n_steps = max(len(times) - 1, math.ceil(4 * (alpha_y + beta_y)))
    dmp = _cartesian_dmp(duration, duration / n_steps, n_weights_per_dim, alpha_y, beta_y)
    dmp.set_weights(weights)
    dmp.configure(start_y=_wxyz(start), goal_y=_wxyz(goal))
    integration_times, poses = dmp.open_loop()
    positions = np.stack([np.interp(times, integration_times, poses[:, k]) for k in range(3)], 1)
    quats = slerp(integration_times, poses[:, [4, 5, 6, 3]], times)
    return np.concatenate([positions, quats], axis=1)
