"""Latency of the inference path: one trajectory, on an idle machine and beside busy processes.

    python benchmarks/bench_latency.py [--points 1000] [--calls 2000] [--busy 2]

A robot's control loop runs beside other work, so what matters is the tail, not only the
median. Every learner is fitted on the built-in handwriting '7' (the ``quick`` preset), then
``generate(label, n_points)`` is timed ``--calls`` times on an idle machine and again while
``--busy`` processes spin on every core; the affine generaliser is timed the same way on the
generated trajectory. Printed: median and p99 in ms, and each method's ratio to lfdkit's GAN
(generation) or affine map (generalisation) measured in the same run: ProMP's ``generate`` is
its library's mean trajectory, DMP's a rollout of its library's DMP.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import platform
import time
from collections.abc import Callable

import numpy as np


def spin(stop: multiprocessing.synchronize.Event) -> None:  # type: ignore[name-defined]
    """Keep one core busy until ``stop`` is set."""
    x = 0.0
    while not stop.is_set():
        for _ in range(100_000):
            x += 1.0


def timings_ms(call: Callable[[], object], calls: int) -> tuple[float, float]:
    """``(median, p99)`` of ``calls`` calls of ``call``, ms, after a warm-up call."""
    call()
    times = np.empty(calls)
    for i in range(calls):
        started = time.perf_counter()
        call()
        times[i] = time.perf_counter() - started
    return 1000.0 * float(np.median(times)), 1000.0 * float(np.percentile(times, 99))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1000, help="samples per trajectory")
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--busy", type=int, default=os.cpu_count() or 2, help="busy processes")
    args = parser.parse_args()

    from lfdkit import compose
    from lfdkit.pipeline import Pipeline
    from lfdkit.registry import GENERALISERS

    print(
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
        f"{platform.python_version()}; {args.points} points, {args.calls} calls"
    )
    generators: dict[str, Callable[[], object]] = {}
    trajectory = None
    for name in ("gan", "promp", "dmp", "mean"):
        pipeline = Pipeline.from_config(
            compose(["experiment=quick", f"learner={name}", "learner.progress=false"])
            if name == "gan"
            else compose(["experiment=quick", f"learner={name}"])
        )
        pipeline.fit()
        learner = pipeline.model
        label = learner.labels[0]
        generators[name] = lambda learner=learner, label=label: learner.generate(label, args.points)
        if name == "gan":
            trajectory = learner.generate(label, args.points)
    assert trajectory is not None
    affine = GENERALISERS.build("affine", {})
    start = trajectory.positions[0] + [0.3, -0.2]
    goal = trajectory.positions[-1] * 1.5 + [0.2, 0.1]
    generalisers = {"affine": lambda: affine.generalise(trajectory, start, goal)}

    stop = multiprocessing.Event()
    for load in ("idle", f"{args.busy} busy processes"):
        workers = []
        if load != "idle":
            workers = [multiprocessing.Process(target=spin, args=(stop,)) for _ in range(args.busy)]
            for worker in workers:
                worker.start()
            time.sleep(0.5)
        try:
            results = {name: timings_ms(call, args.calls) for name, call in generators.items()}
            results |= {name: timings_ms(call, args.calls) for name, call in generalisers.items()}
        finally:
            stop.set()
            for worker in workers:
                worker.join()
            stop.clear()
        print(f"\n{load}:")
        print(f"{'method':<22}{'median ms':>11}{'p99 ms':>10}{'median / ours':>15}")
        for name, (median, p99) in results.items():
            ours = results["affine" if name == "affine" else "gan"][0]
            kind = "generalise" if name == "affine" else "generate"
            print(f"{name + ' ' + kind:<22}{median:>11.4f}{p99:>10.4f}{median / ours:>15.2f}")


if __name__ == "__main__":
    main()
