"""GAN generation speed: one trajectory, and a batch of trajectories in one call.

    python benchmarks/bench_generation.py [--checkpoint outputs/<run>/learner] [--points 1000]

Without ``--checkpoint`` the default ``gan`` learner is first trained on the handwriting '7'
(the quick preset: 2D, planar preprocessing, Bezier augmentation). Reported: the median time of
``generate(label, n_points)`` over ``--calls`` calls (the paper reports 23 ms for its GAN), and of
``generate_batch(label, n, n_points)``. Times are in the learner's input space (the pipeline's
inverse preprocessing is not included). The other methods' generation times are in
``bench_methods.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np
import torch

from lfdkit.config import compose
from lfdkit.learners.gan import GanLearner
from lfdkit.pipeline import Pipeline


def median_ms(fn, calls: int) -> float:
    fn()
    times = []
    for _ in range(calls):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return 1000.0 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, help="a saved gan learner folder")
    parser.add_argument("--points", type=int, default=1000, help="samples per trajectory")
    parser.add_argument("--batch", type=int, default=1000, help="trajectories per batch call")
    parser.add_argument("--calls", type=int, default=1000)
    args = parser.parse_args()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
        f"{platform.python_version()}, torch {torch.__version__} ({torch.get_num_threads()} "
        "threads)"
    )
    if args.checkpoint:
        learner = GanLearner.load(args.checkpoint)
    else:
        pipeline = Pipeline.from_config(
            compose(["experiment=quick", "learner=gan", "learner.progress=false"])
        )
        started = time.perf_counter()
        pipeline.fit()
        learner = pipeline.learner
        print(f"trained the default gan on '7' in {time.perf_counter() - started:.1f} s")
    label = learner.labels[0]
    print(
        f"generator: {learner.params['depth']} x {learner.params['width']} hidden, "
        f"{learner.params['n_points']} internal points, latent {learner.params['latent_dim']}"
    )
    one = median_ms(lambda: learner.generate(label, args.points), args.calls)
    print(f"generate({label!r}, {args.points} points): {one:.3f} ms (median of {args.calls})")
    calls = max(args.calls // 100, 5)
    batch = median_ms(lambda: learner.generate_batch(label, args.batch, args.points), calls)
    print(
        f"generate_batch({label!r}, {args.batch}, {args.points} points): {batch:.1f} ms "
        f"({batch / args.batch * 1000:.1f} us per trajectory, median of {calls})"
    )


if __name__ == "__main__":
    main()
