"""Reference points for the nearest-sample ratio of ``bench_ablation.py`` (issue 21), with no
learner: what replaying the Bézier training set scores, and what a Gaussian fitted to it does.

    OMP_NUM_THREADS=1 python benchmarks/ratio_references.py [--sigmas 0 1 2] [--samples 50]

Per LASA shape and sigma, on ``bench_ablation``'s protocol (5 noisy training demos, 2 clean
held out, seed 0), the ratio (nearest of ``--samples`` trajectories over nearest clean training
demo, mean of the 2 held-out demos) of:

* ``reconstructions``: the 5 Bézier reconstructions themselves (a learner that stores them);
* ``training set``: ``--samples`` trajectories drawn from the Bézier training set
  (reconstructions and augmented copies: a learner that replays what it was given);
* ``gaussian, 5``: a Gaussian with the reconstructions' mean and covariance (in their span);
* ``gaussian, set``: a Gaussian with the whole training set's mean and covariance.

It prints each one's median and mean over the shapes.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from bench_ablation import N_POINTS
from bench_lasa import config, split

from lfdkit.datasets.lasa import SHAPES, LasaDataset
from lfdkit.filters.resample import resample_demo
from lfdkit.metrics import modes
from lfdkit.registry import REPRESENTATIONS

KINDS = ("reconstructions", "training set", "gaussian, 5", "gaussian, set")


def gaussian(trajectories: list[np.ndarray], n: int, rng: np.random.Generator) -> list:
    """``n`` draws of the Gaussian with the trajectories' mean and (sample) covariance."""
    flat = np.stack(trajectories).reshape(len(trajectories), -1)
    centred = flat - flat.mean(axis=0)
    draws = flat.mean(axis=0) + rng.standard_normal((n, len(flat))) @ centred / np.sqrt(
        len(flat) - 1
    )
    return list(draws.reshape(n, *trajectories[0].shape))


def ratios(shape: str, sigma: float, n_samples: int) -> dict[str, float]:
    train, _, _ = split(shape, sigma)
    clean = [resample_demo(d, N_POINTS).positions for d in LasaDataset(shape=shape).load()]
    held, training = clean[len(train) :], clean[: len(train)]
    representation = REPRESENTATIONS.build("bezier", config("representation", "bezier"))
    representation.fit(train)
    made = representation.training_set(np.random.default_rng(0))
    made = [resample_demo(d, N_POINTS).positions for d in made]
    rng = np.random.default_rng(0)
    drawn = {
        "reconstructions": made[: len(train)],
        "training set": [made[i] for i in rng.choice(len(made), n_samples)],
        "gaussian, 5": gaussian(made[: len(train)], n_samples, rng),
        "gaussian, set": gaussian(made, n_samples, rng),
    }
    return {k: float(np.mean(modes.generalisation(v, held, training))) for k, v in drawn.items()}


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sigmas", nargs="*", type=float, default=[0.0, 1.0, 2.0])
    parser.add_argument("--shapes", nargs="*", default=list(SHAPES), choices=SHAPES)
    parser.add_argument("--samples", type=int, default=50)
    args = parser.parse_args(argv)
    for sigma in args.sigmas:
        rows = [ratios(shape, sigma, args.samples) for shape in args.shapes]
        for kind in KINDS:
            values = [row[kind] for row in rows]
            print(
                f"sigma {sigma:g}  {kind:<16} ratio median {np.median(values):.3f}  "
                f"mean {np.mean(values):.3f}  ({len(values)} shapes)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
