"""Wall time of one 8-job sweep under Hydra's basic launcher and under joblib, same machine.

    python benchmarks/bench_launchers.py [--n-jobs 2] [--repeats 1] [--learner gan|mean]

The sweep: 8 LASA shapes, one job each, trained on 5 demonstrations and scored on the last 2
(``split.n_test=2``), no figures. ``--learner gan`` (default) trains the GAN for
``--epochs`` epochs, a few seconds a job; ``--learner mean`` jobs take milliseconds, so their
times are the launchers' own overhead. Each sweep is a fresh ``python -m lfdkit -m ...``
process, timed from start to exit; one single-job run first fills numba's compile caches so
neither launcher pays for compilation. The basic launcher runs the jobs one after another in
its own process (torch and BLAS use every core); joblib's loky workers are new processes that
import everything again, each limited to ``cpus // n_jobs`` BLAS/OpenMP threads. Both sweeps
must give the same metrics: their largest relative DTW difference is printed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

SHAPES = "Angle,BendedLine,CShape,GShape,JShape,LShape,NShape,Sshape"


def sweep_overrides(learner: str, epochs: int) -> list[str]:
    common = [
        "dataset=lasa",
        f"dataset.shape={SHAPES}",
        "split.n_test=2",
        "metrics=[mse,dtw]",
        "report.figures=false",
        f"learner={learner}",
    ]
    if learner == "gan":
        common += [f"learner.epochs={epochs}", "learner.min_epochs=1", "learner.progress=false"]
    return common


def run_sweep(overrides: list[str], sweep_dir: Path, n_jobs: int) -> tuple[float, dict[str, float]]:
    """Seconds from start to exit of one ``n_jobs`` multirun, and ``{shape: DTW}`` of its jobs."""
    command = [sys.executable, "-m", "lfdkit", "-m", *overrides, f"hydra.sweep.dir={sweep_dir}"]
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    elapsed = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"sweep failed ({done.returncode}):\n{done.stderr[-3000:]}")
    dtw = {}
    for metrics_file in sorted(sweep_dir.glob("*/metrics.json")):
        metrics = json.loads(metrics_file.read_text())
        dtw[metrics["label"]] = metrics["reproduction"]["dtw"]
    if len(dtw) != n_jobs:
        raise SystemExit(f"{sweep_dir}: {len(dtw)} reports, expected {n_jobs}")
    return elapsed, dtw


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n-jobs", type=int, default=2, help="joblib workers")
    parser.add_argument("--repeats", type=int, default=1, help="sweeps per launcher")
    parser.add_argument("--learner", choices=["gan", "mean"], default="gan")
    parser.add_argument("--epochs", type=int, default=100, help="GAN epochs per job")
    args = parser.parse_args(argv)

    print(
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python {platform.python_version()}"
    )
    names = ("hydra-core", "hydra-joblib-launcher", "joblib", "torch", "numpy")
    print("; ".join(f"{name} {version(name)}" for name in names))
    overrides = sweep_overrides(args.learner, args.epochs)
    launchers = {
        "basic": [],
        f"joblib n_jobs={args.n_jobs}": [
            "hydra/launcher=joblib",
            f"hydra.launcher.n_jobs={args.n_jobs}",
        ],
    }
    n = len(SHAPES.split(","))
    with tempfile.TemporaryDirectory(prefix="bench_launchers") as scratch:
        warm_up = [
            o if not o.startswith("dataset.shape=") else "dataset.shape=Angle" for o in overrides
        ]
        run_sweep(warm_up, Path(scratch) / "warm_up", 1)
        times: dict[str, list[float]] = {name: [] for name in launchers}
        results: dict[str, dict[str, float]] = {}
        for repeat in range(args.repeats):
            for name, launcher in launchers.items():
                sweep_dir = Path(scratch) / f"{name.split()[0]}_{repeat}"
                elapsed, results[name] = run_sweep([*launcher, *overrides], sweep_dir, n)
                times[name].append(elapsed)
    n = len(SHAPES.split(","))
    print(
        f"sweep: {n} jobs, learner={args.learner}"
        + (f", {args.epochs} epochs" if args.learner == "gan" else "")
    )
    basic = min(times["basic"])
    for name, measured in times.items():
        best = min(measured)
        every = ", ".join(f"{t:.1f}" for t in measured)
        print(
            f"{name:<16} {best:7.1f} s  ({best / n:.2f} s/job)  basic/this = {basic / best:.2f}x"
            f"  (every sweep: {every} s)"
        )
    first, second = results.values()
    worst = max(abs(first[k] - second[k]) / abs(first[k]) for k in first)
    print(f"largest relative DTW difference between the launchers: {worst:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
