"""Soft-DTW forward + backward speed, against tslearn's PyTorch soft-DTW loss in the same run.

    python benchmarks/bench_softdtw.py [--batch 64] [--points 200] [--dims 2] [--dtype float32]

Each method computes the squared Euclidean costs of ``batch`` pairs of ``points x dims``
trajectories, soft-DTW (gamma 0.1) and the gradient of the batch mean with respect to the first
trajectories (``loss.backward()``). Reported: the best of ``--repeats`` timings (the rounds
interleave the methods, so a busy machine slows them alike), in matrix cells (batch x points x
points) per second, and the ratio to tslearn's ``SoftDTWLossPyTorch``. Also timed: the torch
backend on CPU tensors (the path CUDA tensors take), the numba kernel on one thread, and
DILATE (soft-DTW plus the temporal term, whose backward is a Hessian-vector product).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from importlib.metadata import version

import numba
import torch

from lfdkit.learners.gan.dilate import dilate
from lfdkit.learners.gan.softdtw import soft_dtw, squared_euclidean_cost

GAMMA = 0.1


def best_time(fn: Callable[[], None], repeats: int) -> list[float]:
    fn()  # warm-up (numba compilation is cached on disk after the first run)
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--dims", type=int, default=2)
    parser.add_argument("--dtype", choices=["float32", "float64"], default="float32")
    parser.add_argument("--repeats", type=int, default=5, help="timings per round")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    from tslearn.metrics import SoftDTWLossPyTorch

    dtype = getattr(torch, args.dtype)
    generator = torch.Generator().manual_seed(0)
    shape = (args.batch, args.points, args.dims)
    x = torch.randn(shape, dtype=dtype, generator=generator).cumsum(1).requires_grad_(True)
    y = torch.randn(shape, dtype=dtype, generator=generator).cumsum(1)
    tslearn_loss = SoftDTWLossPyTorch(gamma=GAMMA)
    threads = numba.get_num_threads()

    def ours(backend: str = "auto") -> None:
        x.grad = None
        soft_dtw(squared_euclidean_cost(x, y), GAMMA, backend).mean().backward()

    def ours_one_thread() -> None:
        numba.set_num_threads(1)
        try:
            ours()
        finally:
            numba.set_num_threads(threads)

    def tslearn() -> None:
        x.grad = None
        tslearn_loss(x, y).mean().backward()

    def dilate_loss() -> None:
        x.grad = None
        dilate(x, y, 0.5, GAMMA).loss.mean().backward()

    methods: dict[str, Callable[[], None]] = {
        "tslearn SoftDTWLossPyTorch": tslearn,
        f"lfdkit soft-DTW (numba, {threads} threads)": ours,
        "lfdkit soft-DTW (numba, 1 thread)": ours_one_thread,
        "lfdkit soft-DTW (torch backend, CPU)": lambda: ours("torch"),
        "lfdkit DILATE (soft-DTW + temporal, HVP)": dilate_loss,
    }
    best = dict.fromkeys(methods, float("inf"))
    for _ in range(args.rounds):
        for name, fn in methods.items():
            best[name] = min(best[name], *best_time(fn, args.repeats))

    cells = args.batch * args.points * args.points
    print(
        f"machine: {platform.machine()} {platform.processor() or ''}, {os.cpu_count()} CPUs, "
        f"python {platform.python_version()}, torch {torch.__version__} "
        f"({torch.get_num_threads()} threads), numba {numba.__version__} "
        f"({numba.threading_layer()}), tslearn {version('tslearn')}"
    )
    print(
        f"forward + backward, batch {args.batch} x {args.points} points x {args.dims} dims, "
        f"{args.dtype}, gamma {GAMMA}; best of {args.rounds * args.repeats}"
    )
    reference = best["tslearn SoftDTWLossPyTorch"]
    for name, seconds in best.items():
        print(
            f"  {name:44s} {seconds * 1e3:8.1f} ms  {cells / seconds / 1e6:8.1f} Mcells/s  "
            f"{reference / seconds:5.2f}x tslearn"
        )


if __name__ == "__main__":
    main()
