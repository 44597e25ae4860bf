"""Generation and generalisation times of every method, side by side, in one run.

    python benchmarks/bench_methods.py [--threads 1] [--shape Sshape] [--gan epochs=20 ...]

All learners fit the same LASA demonstrations (7 demos, 1000 points, dataset units, no
preprocessing) and generate 1000 points; all generalisers adapt the same 1000-point trajectory
(the first demonstration) to a start and goal far from the demonstrations. Times are medians
over repeated calls after one warm-up call. Ratios are to lfdkit's methods: the GAN learner for
generation (the ``mean`` learner when no ``gan`` is registered) and the affine generaliser for
generalisation.

Threads: BLAS/OpenMP thread counts are set through OMP_NUM_THREADS, OPENBLAS_NUM_THREADS and
MKL_NUM_THREADS *before* numpy is imported (``--threads``, default 1), and torch's intra-op
threads with ``torch.set_num_threads``; the gmr learner also limits BLAS threads itself during
fitting (``blas_threads``). With several BLAS threads gmr's EM ran 15-50x slower on a 2-core
machine.
"""

from __future__ import annotations

import argparse
import os
import sys


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=1, help="BLAS/OpenMP/torch threads")
    parser.add_argument("--shape", default="Sshape", help="LASA shape")
    parser.add_argument("--budget", type=float, default=1.0, help="seconds of timing per method")
    parser.add_argument(
        "--gan", nargs="*", default=[], metavar="KEY=VALUE", help="GAN learner parameters"
    )
    return parser.parse_args(argv)


ARGS = parse_args(sys.argv[1:])
for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[variable] = str(ARGS.threads)

import platform  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from importlib.metadata import PackageNotFoundError, version  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from lfdkit.config import option_node  # noqa: E402
from lfdkit.datasets.lasa import LasaDataset  # noqa: E402
from lfdkit.discovery import load_plugins  # noqa: E402
from lfdkit.metrics.trajectory import procrustes  # noqa: E402
from lfdkit.registry import GENERALISERS, LEARNERS  # noqa: E402
from lfdkit.task import Task  # noqa: E402


def median_ms(call: Callable[[], object], budget_s: float) -> tuple[float, int]:
    """Median wall time of ``call`` in ms over as many calls as fit ``budget_s`` (3 to 2000)."""
    call()  # warm-up: imports, caches
    started = time.perf_counter()
    call()
    once = time.perf_counter() - started
    repeats = int(min(max(budget_s / max(once, 1e-9), 3), 2000))
    durations = []
    for _ in range(repeats):
        started = time.perf_counter()
        call()
        durations.append(time.perf_counter() - started)
    return 1000.0 * float(np.median(durations)), repeats


def versions() -> str:
    found = []
    for name in ("numpy", "scipy", "movement_primitives", "gmr", "torch"):
        try:
            found.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            continue
    return ", ".join(found)


def gan_params() -> dict[str, object]:
    """The ``gan`` learner's default parameters with the ``--gan KEY=VALUE`` overrides."""
    node = option_node("learner", "gan")
    params = {k: v for k, v in node.items() if k != "name"}
    for item in ARGS.gan:
        key, _, value = item.partition("=")
        params[key] = yaml.safe_load(value)
    return params


def main() -> int:
    load_plugins()
    if "gan" in LEARNERS:
        import torch

        torch.set_num_threads(ARGS.threads)
    demos = LasaDataset(shape=ARGS.shape).load()
    print(f"machine: {platform.machine()} {platform.processor() or ''}, {os.cpu_count()} CPUs")
    print(f"python {platform.python_version()}; {versions()}")
    print(f"threads: {ARGS.threads} (BLAS/OpenMP env vars set before importing numpy)")
    print(f"data: LASA {ARGS.shape}, {len(demos)} demos x {demos[0].n_points} points\n")

    learners = {"mean": {}, "dmp": {}, "promp": {}, "gmr": {}}
    if "gan" in LEARNERS:
        learners = {"gan": gan_params(), **learners}
    reference = "gan" if "gan" in LEARNERS else "mean"
    generation = {}
    for name, params in learners.items():
        learner = LEARNERS.build(name, params)
        started = time.perf_counter()
        learner.fit(demos)
        fit_s = time.perf_counter() - started
        generation[name] = (*median_ms(learner.generate, ARGS.budget), fit_s)
    title = f"generation ({demos[0].n_points} points)"
    print(f"{title:<30}{'median ms':>10}{'calls':>8}{'fit s':>8}{'ratio to ' + reference:>16}")
    for name, (ms, calls, fit_s) in generation.items():
        ratio = ms / generation[reference][0]
        print(f"  {name:<28}{ms:>10.3f}{calls:>8d}{fit_s:>8.2f}{ratio:>15.1f}x")

    trajectory = demos[0]
    start, goal = np.array([-150.0, 120.0]), np.array([60.0, -90.0])
    generalisers = {
        "affine (off_chord=kept)": ("affine", {"off_chord": "kept"}),
        "affine (off_chord=scaled)": ("affine", {"off_chord": "scaled"}),
        "dmp": ("dmp", {}),
        "promp": ("promp", {}),
    }
    results = {}
    for label, (name, params) in generalisers.items():
        generaliser = GENERALISERS.build(name, params)

        def call(generaliser=generaliser) -> object:
            return generaliser.generalise(trajectory, Task(start, goal), demos=demos)

        ms, calls = median_ms(call, ARGS.budget)
        shape_error = procrustes(call().positions, trajectory.positions)
        results[label] = (ms, calls, shape_error)
    affine_ms = results["affine (off_chord=kept)"][0]
    title = f"generalisation ({trajectory.n_points} points)"
    print(f"\n{title:<30}{'median ms':>10}{'calls':>8}{'Procrustes':>12}{'ratio to affine':>16}")
    for label, (ms, calls, shape_error) in results.items():
        print(f"  {label:<28}{ms:>10.4f}{calls:>8d}{shape_error:>12.4f}{ms / affine_ms:>15.1f}x")
    verdict = "met" if affine_ms < 0.2 else "NOT met"
    print(
        f"\ntarget: affine generalisation of 1000 points under 0.2 ms: {verdict} ({affine_ms:.4f} ms)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
