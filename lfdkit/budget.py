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
from pathlib import Path
from typing import TypeVar

from lfdkit.errors import ConfigError

T = TypeVar("T")

#: Bytes of a float64 / float32.
FLOAT64, FLOAT32 = 8, 4
#: The longest drawing a robot accepts, seconds of motion (the UR5e simulates at about real
#: time: longer drawings would run for over 10 minutes; their waypoints, and the memory they
#: take, grow with the time).
MAX_SIMULATED_S = 600.0


#: Where the kernel shows this process's cgroups and resource use (tests point them elsewhere).
PROC_SELF = Path("/proc/self")
CGROUP_ROOT = Path("/sys/fs/cgroup")
#: A cgroup v1 limit at least this large means "no limit" (the kernel writes 2^63 - page).
UNLIMITED = 1 << 62


def available_memory() -> int:
    """Bytes of memory this process can still use: the least of what the machine has left
    (``MemAvailable`` on Linux, else the physical memory), what its cgroups allow (cgroup v2
    ``memory.max``, v1 ``memory.limit_in_bytes``, minus what they use; a container's limit) and
    what its address-space and data limits allow (``ulimit -v``, ``ulimit -d``)."""
    found = [_machine_left(), *_cgroup_left(), *_rlimits_left()]
    return max(0, min(found))


def _machine_left() -> int:
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def _number(path: Path) -> int | None:
    """The integer in the file ``path`` (``None``: absent, unreadable or ``max``)."""
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def _reclaimable(stat_file: Path, key: str) -> int:
    """The page cache the kernel would drop before refusing memory (``key`` in memory.stat)."""
    try:
        for line in stat_file.read_text().splitlines():
            name, _, value = line.partition(" ")
            if name == key:
                return int(value)
    except (OSError, ValueError):
        pass
    return 0


def _cgroup_left() -> list[int]:
    """Bytes each memory cgroup of this process (and each above it) has left, where set."""
    try:
        lines = (PROC_SELF / "cgroup").read_text().splitlines()
    except OSError:
        return []
    left = []
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, path = parts
        if controllers == "":  # cgroup v2: one unified hierarchy
            root = CGROUP_ROOT if (CGROUP_ROOT / "cgroup.controllers").exists() else None
            root = root or CGROUP_ROOT / "unified"
            files = ("memory.max", "memory.current", "inactive_file")
        elif "memory" in controllers.split(","):
            root = CGROUP_ROOT / "memory"
            files = ("memory.limit_in_bytes", "memory.usage_in_bytes", "total_inactive_file")
        else:
            continue
        for folder in _up_from(root, path):
            limit, used = _number(folder / files[0]), _number(folder / files[1])
            if limit is not None and limit < UNLIMITED and used is not None:
                used -= _reclaimable(folder / "memory.stat", files[2])
                left.append(limit - max(used, 0))
    return left


def _up_from(root: Path, path: str) -> list[Path]:
    """The folders of cgroup ``path`` under ``root``, from the deepest that exists up to
    ``root`` (inside a container, the path names a folder outside its view: then ``root``)."""
    folder = root / path.strip("/")
    while folder != root and not folder.is_dir():
        folder = folder.parent
    chain = [folder]
    while folder != root and root in folder.parents:
        folder = folder.parent
        chain.append(folder)
    return chain


def _rlimits_left() -> list[int]:
    """Bytes ``ulimit -v`` (address space) and ``ulimit -d`` (data) leave, where set."""
    import resource

    left = []
    for limit, field in ((resource.RLIMIT_AS, "VmSize:"), (resource.RLIMIT_DATA, "VmData:")):
        soft, _ = resource.getrlimit(limit)
        if soft == resource.RLIM_INFINITY:
            continue
        used = 0
        try:
            for line in (PROC_SELF / "status").read_text().splitlines():
                if line.startswith(field):
                    used = int(line.split()[1]) * 1024
        except (OSError, ValueError):
            pass
        left.append(soft - used)
    return left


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
