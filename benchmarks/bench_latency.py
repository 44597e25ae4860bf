"""Latency of the inference path: one trajectory, on an idle machine and beside busy processes.

    OMP_NUM_THREADS=1 python benchmarks/bench_latency.py [--points 1000] [--calls 2000]
        [--busy 2] [--period-ms 2] [--budget-s 3]

A robot's control loop runs beside other work, so what matters is the tail, not only the
median. Every learner is fitted on the built-in handwriting '7' (the ``quick`` preset); then
``generate(label, n_points)`` and each generaliser (to a new start and goal) are timed on an
idle machine and again while ``--busy`` processes spin on every core, two ways:

* back to back: ``--calls`` calls in a row, as a batch job would make them. A loop that never
  sleeps is a CPU hog to the scheduler, and beside busy processes it loses the core for a
  whole time slice (about 4 ms) now and then;
* paced: one call every ``--period-ms`` ms with a sleep in between, as a control loop makes
  them; a task that sleeps is woken ahead of the busy ones.

A method is called at most ``--budget-s`` seconds per measurement (DMP's rollout takes tens of
ms), so its percentiles may rest on fewer calls: the count is printed. Printed: median and p99
in ms, and how many times longer the median of ProMP's ``mean_trajectory`` (``promp /``) and
of DMP's rollout (``dmp /``) is, measured in the same run: the ``promp`` and ``dmp`` learners'
``generate``, and for generalisation the ``promp`` and ``dmp`` generalisers (conditioning the
ProMP; imitating the trajectory with a DMP and rolling it out to the new goal). ``affine per
1000 points`` is a 10x longer trajectory's time over 10: the cost that grows with the
trajectory, without the fixed cost of fitting the map.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: The issue's targets (ms): one trajectory on an idle core, p99 beside busy cores.
TARGET_MEDIAN_MS, TARGET_P99_MS = 0.05, 0.2
#: The row timing a 10x longer trajectory, reported per 1000 points (its times over 10).
PER_1000 = "affine per 1000 points"


def spin(stop: multiprocessing.synchronize.Event) -> None:  # type: ignore[name-defined]
    """Keep one core busy until ``stop`` is set."""
    x = 0.0
    while not stop.is_set():
        for _ in range(100_000):
            x += 1.0


@dataclass
class Timing:
    """Median and p99 of one measurement, in ms, and the number of calls they rest on."""

    median: float
    p99: float
    calls: int


def timed(call: Callable[[], object], calls: int, period_s: float, budget_s: float) -> Timing:
    """``calls`` calls of ``call`` (fewer if they would take over ``budget_s``), one every
    ``period_s`` seconds (0: back to back), after 3 warm-up calls (the fastest sizes the run)."""
    warm_up = []
    for _ in range(3):
        started = time.perf_counter()
        call()
        warm_up.append(time.perf_counter() - started)
    calls = max(10, min(calls, int(budget_s / max(min(warm_up), period_s))))
    durations = np.empty(calls)
    tick = time.perf_counter()
    for i in range(calls):
        if period_s:
            tick += period_s
            pause = tick - time.perf_counter()
            if pause > 0:
                time.sleep(pause)
        begun = time.perf_counter()
        call()
        durations[i] = time.perf_counter() - begun
    return Timing(
        1e3 * float(np.median(durations)), 1e3 * float(np.percentile(durations, 99)), calls
    )


def methods(
    n_points: int,
) -> tuple[dict[str, Callable[[], object]], dict[str, Callable[[], object]]]:
    """``(generators, generalisers)``: the calls to time, by name."""
    from lfdkit import compose
    from lfdkit.pipeline import Pipeline
    from lfdkit.registry import GENERALISERS
    from lfdkit.task import Task

    generators: dict[str, Callable[[], object]] = {}
    trajectory = None
    for name in ("gan", "mean", "promp", "dmp"):
        extra = ["learner.progress=false"] if name == "gan" else []
        pipeline = Pipeline.from_config(compose(["experiment=quick", f"learner={name}", *extra]))
        pipeline.fit()
        learner, label = pipeline.model, pipeline.model.labels[0]
        generators[f"{name} generate"] = lambda learner=learner, label=label: learner.generate(
            label, n_points
        )
        if name == "gan":  # the trajectory and demonstrations the generalisers get
            trajectory, demos = learner.generate(label, n_points), pipeline.train
            longer = learner.generate(label, 10 * n_points)
    assert trajectory is not None
    start = trajectory.positions[0] + [3.0, -2.0]
    goal = trajectory.positions[-1] * 1.5 + [2.0, 1.0]
    task = Task(start, goal)
    generalisers: dict[str, Callable[[], object]] = {}
    for name in ("affine", "promp", "dmp"):
        generaliser = GENERALISERS.build(name, {})
        generalisers[f"{name} generalise"] = lambda g=generaliser: g.generalise(
            trajectory, task, demos=demos
        )
    affine = GENERALISERS.build("affine", {})
    generalisers[PER_1000] = lambda: affine.generalise(longer, task)
    return generators, generalisers


def ratio(value: float, reference: float) -> str:
    """How many times ``reference`` takes longer than ``value``."""
    return f"{reference / value:.3g}x"


def print_table(
    load: str, back: dict[str, Timing], paced: dict[str, Timing], period_ms: float
) -> None:
    print(f"\n{load}:")
    print(
        f"{'method':<24}{'back to back: median':>21}{'p99':>9}{'calls':>7}"
        f"{f'paced {period_ms:g} ms: median':>24}{'p99':>9}{'calls':>7}{'promp /':>10}{'dmp /':>10}"
    )
    for name, timing in back.items():
        kind = "generalise" if name == PER_1000 or name.endswith("generalise") else "generate"
        promp, dmp = back[f"promp {kind}"].median, back[f"dmp {kind}"].median
        pace = paced[name]
        print(
            f"{name:<24}{timing.median:>21.4f}{timing.p99:>9.4f}{timing.calls:>7}"
            f"{pace.median:>24.4f}{pace.p99:>9.4f}{pace.calls:>7}"
            f"{ratio(timing.median, promp):>10}{ratio(timing.median, dmp):>10}"
        )


def verdict(results: dict[str, tuple[dict[str, Timing], dict[str, Timing]]]) -> None:
    """The issue's targets, met or not, for lfdkit's own methods."""
    idle, busy = results["idle"], results["busy"]
    print(f"\ntargets: median <= {TARGET_MEDIAN_MS} ms idle, paced p99 <= {TARGET_P99_MS} ms busy")
    for name in ("gan generate", "mean generate", "affine generalise", PER_1000):
        median, p99 = idle[0][name].median, busy[1][name].p99
        verdicts = (
            "met" if median <= TARGET_MEDIAN_MS else "missed",
            "met" if p99 <= TARGET_P99_MS else "missed",
        )
        print(
            f"  {name:<24}idle median {median:.4f} ms ({verdicts[0]}); busy paced p99 "
            f"{p99:.4f} ms ({verdicts[1]}); busy back-to-back p99 {busy[0][name].p99:.3f} ms"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1000, help="samples per trajectory")
    parser.add_argument("--calls", type=int, default=2000, help="calls per measurement, at most")
    parser.add_argument("--busy", type=int, default=os.cpu_count() or 2, help="busy processes")
    parser.add_argument("--period-ms", type=float, default=2.0, help="the paced loop's period")
    parser.add_argument("--budget-s", type=float, default=3.0, help="seconds per measurement")
    args = parser.parse_args()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
        f"{platform.python_version()}, numpy {np.__version__}, OMP_NUM_THREADS="
        f"{os.environ.get('OMP_NUM_THREADS')}; load average {os.getloadavg()[0]:.2f} before; "
        f"{args.points} points"
    )
    generators, generalisers = methods(args.points)
    calls = {**generators, **generalisers}
    stop = multiprocessing.Event()
    results = {}
    for load in ("idle", "busy"):
        workers = []
        if load == "busy":
            workers = [multiprocessing.Process(target=spin, args=(stop,)) for _ in range(args.busy)]
            for worker in workers:
                worker.start()
            time.sleep(0.5)
        try:
            back = {n: timed(c, args.calls, 0.0, args.budget_s) for n, c in calls.items()}
            period = args.period_ms / 1e3
            paced = {n: timed(c, args.calls, period, args.budget_s) for n, c in calls.items()}
            for measured in (back, paced):
                long = measured[PER_1000]
                measured[PER_1000] = Timing(long.median / 10, long.p99 / 10, long.calls)
        finally:
            stop.set()
            for worker in workers:
                worker.join()
            stop.clear()
        results[load] = (back, paced)
        title = "idle" if load == "idle" else f"{args.busy} busy processes"
        print_table(f"{title} (load average {os.getloadavg()[0]:.2f})", back, paced, args.period_ms)
    verdict(results)


if __name__ == "__main__":
    main()
