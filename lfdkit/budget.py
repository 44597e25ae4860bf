"""Up-front estimates of what a run will cost, so that what cannot fit is refused at once.

A config value can ask for more than the machine has: ``robot.max_speed=1e-7`` times a
10 cm path into 10^7 s of motion (10^8 waypoints), ``learner.width=10**6`` a GAN with 10^12
weights, ``robot.max_speed=1e-5`` an hour of simulation. Each plugin estimates its own size where it
is built or planned, from numbers it knows, and calls :func:`check_memory` or
:func:`check_simulated_time`; these raise :class:`~lfdkit.errors.ConfigError` with the
estimate, the limit and the key to change. The estimates are lower bounds (they count the
largest arrays only), so nothing that would fit is refused.

Long simulations show progress through :func:`progress` (tqdm, on terminals only).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from typing import TypeVar

from lfdkit.errors import ConfigError

T = TypeVar("T")

#: Bytes of a float64 / float32.
FLOAT64, FLOAT32 = 8, 4
#: The longest drawing a robot accepts, seconds of motion (the UR5e simulates at about real
#: time: longer drawings would run for over 10 minutes; their waypoints, and the memory they
#: take, grow with the time).
MAX_SIMULATED_S = 600.0


def available_memory() -> int:
    """Bytes of memory this process can still use: ``MemAvailable`` on Linux, else the
    physical memory."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def gib(n_bytes: float) -> str:
    """``"1.5 GiB"``."""
    return f"{n_bytes / 2**30:.3g} GiB"


def check_memory(n_bytes: float, what: str, remedy: str) -> None:
    """Raise :class:`ConfigError` when ``n_bytes`` (an estimate of what ``what`` will
    allocate) exceeds :func:`available_memory`; ``remedy`` says which key to change
    (``"lower learner.width"``)."""
    limit = available_memory()
    if n_bytes > limit:
        raise ConfigError(
            f"{what} needs about {gib(n_bytes)} of memory, more than the {gib(limit)} "
            f"available; {remedy}"
        )


def check_simulated_time(seconds: float, what: str, remedy: str) -> None:
    """Raise :class:`ConfigError` when a simulation would last more than
    :data:`MAX_SIMULATED_S` of simulated time; ``remedy`` says which key to change."""
    if seconds > MAX_SIMULATED_S:
        raise ConfigError(
            f"{what} would simulate {seconds:.4g} s of motion, more than the "
            f"{MAX_SIMULATED_S:g} s lfdkit simulates in one run; {remedy}"
        )


def trajectory_bytes(n_points: float, n_dims: int = 3, copies: int = 4) -> float:
    """Lower bound of the memory that ``copies`` float64 arrays ``(n_points, n_dims)`` take
    (a stage holds its input, its output and a few intermediates)."""
    return float(n_points) * n_dims * FLOAT64 * copies


def gan_training_bytes(
    n_points: int, latent_dim: int, width: int, depth: int, batch_size: int, n_dims: int = 2
) -> float:
    """Lower bound of the memory GAN training takes, for one class of ``n_dims``-D
    trajectories: the weights of both MLPs (``width`` units, ``depth`` hidden layers) eight
    times over (weights, gradients, Adam's two moments, the moving average, a checkpoint
    snapshot and its copy), a batch of activations, and soft-DTW's ``(batch, n, n)`` cost,
    value and probability matrices in float64."""
    out = float(n_points) * n_dims
    hidden = float(width) * width * max(depth - 1, 0)
    generator = (1 + latent_dim) * width + hidden + width * out
    discriminator = (out + 1) * width + hidden + width
    weights = 8 * FLOAT32 * (generator + discriminator)
    activations = 4 * FLOAT32 * float(batch_size) * (width * depth + out)
    soft_dtw = 3 * FLOAT64 * float(batch_size) * float(n_points) ** 2
    return weights + activations + soft_dtw


def progress(items: Iterable[T], total: int | None, what: str, unit: str) -> Iterator[T]:
    """``items`` with a tqdm progress bar that appears on terminals when the loop has run
    for more than 2 seconds (short loops and logs stay clean)."""
    from tqdm.auto import tqdm

    yield from tqdm(items, total=total, desc=what, unit=unit, delay=2.0, disable=None)
