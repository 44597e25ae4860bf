"""Issue 12, several modes: classes drawn along several paths, learnt by the GAN and its peers.

    OMP_NUM_THREADS=1 python benchmarks/bench_modes.py [--sets Multi_Models_1 A_two_styles]
        [--methods gan gan-random promp mean] [--samples 50] [--sigmas 0] [--gan KEY=VALUE ...]

Sets: LASA's ``Multi_Models_1``-``4`` (7 demonstrations along 3 paths in ``_1``, along 2 in the
others) and the built-in handwriting class ``A_two_styles`` (7 demos of an 'A' begun at either
foot, alternating). Each set's clean demonstrations are resampled by time to 200 points; its
paths are the connected groups of the nearest-neighbour graph (each demo linked to its nearest
other one). The last demonstration of every path of two or more is held out, the rest train
(with Gaussian noise of ``sigma`` added, as in ``bench_lasa``), so every path keeps a training
demonstration and has a held-out one.

Each method draws ``--samples`` trajectories (``Learner.sample``, seed 0), scored with
:mod:`lfdkit.metrics.modes` at the radius ``spread`` of all 7 clean demonstrations (the largest
distance from a demo to its nearest other one), once with ``pointwise`` distances (mean
Euclidean distance of time-aligned samples, dataset units) and once with ``dtw``:

* ``coverage``: fraction of the held-out demos with a sample within the radius;
* ``precision``: fraction of the samples within the radius of some clean demo;
* ``mean->path``: distance from the method's ``generate()`` trajectory to its nearest demo, in
  radii (a trajectory that averages the paths is far from all of them).

Methods: ``gan`` is the default GAN (``lfdkit/learners/gan/config.py``: latent mixture, cover
pairing, samples at ``temperature`` 1, the training distribution; ``--gan temperature=0.5``
keeps them to the middle of the latent mass) on the default Bezier representation (which does not mix demonstrations);
``gan-random`` the same GAN with random pairing and Gaussian latent noise (the approach that put
most samples between the paths); ``promp`` draws from its weight distribution; ``mean`` has one
trajectory, repeated.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from typing import Any

import numpy as np
from bench_lasa import config, overrides, versions

from lfdkit.datasets.handwriting import HandwritingDataset
from lfdkit.datasets.lasa import LasaDataset
from lfdkit.discovery import load_plugins
from lfdkit.filters.resample import resample_demo
from lfdkit.learners.base import Learner
from lfdkit.metrics.modes import coverage, distances, precision, spread
from lfdkit.registry import LEARNERS, REPRESENTATIONS
from lfdkit.types import Demonstration, DemoSet

N_POINTS = 200
SETS = ("Multi_Models_1", "Multi_Models_2", "Multi_Models_3", "Multi_Models_4", "A_two_styles")
METHODS = ("gan", "gan-random", "promp", "mean")
KINDS = ("pointwise", "dtw")
#: What ``gan-random`` changes: the pairing and latent noise the last attempt used.
RANDOM_PAIRING = {"pairing": "random", "latent": "gaussian"}


def clean_demos(name: str) -> list[Demonstration]:
    if name.startswith("Multi_Models"):
        demos = LasaDataset(shape=name).load()
    else:
        demos = HandwritingDataset(shape=name, n_demos=7).load()
    return [resample_demo(d, N_POINTS) for d in demos]


def paths(demos: list[np.ndarray]) -> list[list[int]]:
    """Groups of demos linked through nearest neighbours (connected components)."""
    between = distances(demos, demos)
    np.fill_diagonal(between, np.inf)
    group = list(range(len(demos)))

    def root(i: int) -> int:
        while group[i] != i:
            i = group[i]
        return i

    for i, j in enumerate(between.argmin(axis=1)):
        group[root(i)] = root(int(j))
    found: dict[int, list[int]] = {}
    for i in range(len(demos)):
        found.setdefault(root(i), []).append(i)
    return sorted(found.values())


def fit(method: str, train: DemoSet, args: argparse.Namespace) -> Learner:
    if method in ("promp", "mean"):
        return LEARNERS.build(method, config("learner", method)).fit(train)
    representation = REPRESENTATIONS.build("bezier", config("representation", "bezier"))
    training = representation.fit(train).training_set(np.random.default_rng(0))
    extra = {"progress": False, **args.gan}
    if method == "gan-random":
        extra.update(RANDOM_PAIRING)
    return LEARNERS.build("gan", config("learner", "gan", extra)).fit(training)


def run_set(name: str, sigma: float, args: argparse.Namespace) -> list[dict[str, Any]]:
    clean = clean_demos(name)
    positions = [d.positions for d in clean]
    groups = paths(positions)
    held = sorted(g[-1] for g in groups if len(g) > 1)
    kept = [i for i in range(len(clean)) if i not in held]
    rng = np.random.default_rng([SETS.index(name), int(round(10 * sigma))])
    noisy = [
        clean[i].with_positions(clean[i].positions + rng.normal(0, sigma, (N_POINTS, 2)))
        for i in kept
    ]
    train = DemoSet(tuple(noisy), clean[0].units)
    radii = {kind: spread(positions, kind) for kind in KINDS}
    label = clean[0].label
    print(
        f"\n{name} sigma {sigma:g}: paths {groups}, held out {held}, radius "
        + ", ".join(f"{kind} {radius:.2f}" for kind, radius in radii.items())
        + f" {clean[0].units}",
        flush=True,
    )
    rows = []
    for method in args.methods:
        started = time.perf_counter()
        learner = fit(method, train, args)
        fit_s = time.perf_counter() - started
        samples = list(learner.sample(label, args.samples, N_POINTS, seed=0))
        expected = learner.generate(label, N_POINTS).positions
        row: dict[str, Any] = {"set": name, "sigma": sigma, "method": method, "fit_s": fit_s}
        for kind, radius in radii.items():
            row[kind] = {
                "coverage": coverage(samples, [positions[i] for i in held], radius, kind),
                "precision": precision(samples, positions, radius, kind),
                "mean_to_path": float(distances([expected], positions, kind).min()) / radius,
                "radius": radius,
            }
        print(
            f"  {method:<11}"
            + "  ".join(
                f"{kind}: coverage {row[kind]['coverage']:4.2f} precision "
                f"{row[kind]['precision']:4.2f} mean->path {row[kind]['mean_to_path']:4.1f}"
                for kind in KINDS
            )
            + f"  fit {fit_s:5.1f} s",
            flush=True,
        )
        rows.append(row)
    return rows


def summary(rows: list[dict[str, Any]], methods: list[str]) -> None:
    for kind in KINDS:
        print(f"\n{kind}: coverage / precision (generate() to its nearest demo, in radii)")
        print(f"{'set':<22}" + "".join(f"{m:>22}" for m in methods))
        for name, sigma in dict.fromkeys((r["set"], r["sigma"]) for r in rows):
            cells = []
            for m in methods:
                (row,) = [
                    r for r in rows if (r["set"], r["sigma"], r["method"]) == (name, sigma, m)
                ]
                scores = row[kind]
                cells.append(
                    f"{scores['coverage']:.2f} / {scores['precision']:.2f} "
                    f"({scores['mean_to_path']:4.1f})"
                )
            print(f"{name + ' s' + format(sigma, 'g'):<22}" + "".join(f"{c:>22}" for c in cells))
        cells = []
        for m in methods:
            chosen = [r[kind] for r in rows if r["method"] == m]
            cov = np.mean([c["coverage"] for c in chosen])
            prec = np.mean([c["precision"] for c in chosen])
            cells.append(f"{cov:.2f} / {prec:.2f}")
        print(f"{'mean':<22}" + "".join(f"{c:>22}" for c in cells))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sets", nargs="*", default=list(SETS), choices=SETS)
    parser.add_argument("--methods", nargs="*", default=list(METHODS), choices=METHODS)
    parser.add_argument("--samples", type=int, default=50)
    parser.add_argument("--sigmas", nargs="*", type=float, default=[0.0])
    parser.add_argument("--gan", nargs="*", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    args.gan = overrides(args.gan)
    load_plugins()
    print(f"machine: {platform.machine()} {platform.processor()}, {os.cpu_count()} CPUs")
    print(f"python {platform.python_version()}; {versions()}")
    print(f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}; gan {args.gan}")
    rows = [
        row for name in args.sets for sigma in args.sigmas for row in run_set(name, sigma, args)
    ]
    summary(rows, list(args.methods))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
