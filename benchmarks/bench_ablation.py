"""Issue 21: which parts of the GAN do work. The default GAN against itself with one part
removed (or added) at a time, the paper's configuration, ProMP's samples and the mean learner,
on the 30 LASA shapes with noisy training demos and clean held-out ones.

    OMP_NUM_THREADS=1 python benchmarks/bench_ablation.py [--shapes Sshape GShape]
        [--sigmas 0 1 2] [--seeds 0 1 2] [--variants gan no-adversarial ...] [--jobs 2]
        [--samples 50] [--json rows.json] [--load rows.json]

``--load rows.json --variants`` (no names) prints the summary of earlier rows and fits nothing.

The protocol is ``bench_lasa``'s: each shape's 7 demonstrations resampled by time to 200
points, Gaussian noise of sigma on the first 5 (the training demos), the last 2 held out clean.
Every variant is fitted once per shape, sigma and seed (the seed of the GAN and of the Bézier
augmentation, and of the samples drawn), and scored on

* reproduction, its ``generate()`` trajectory: ``mse`` to the pointwise mean of the 5 clean
  training demos (for the 4 ``Multi_Models`` shapes, to the mean of the path it is nearest to:
  ``bench_lasa.paths``), ``dtw`` to the 2 held-out demos;
* its samples, ``--samples`` (50) of ``Learner.sample`` (:mod:`lfdkit.metrics.modes`):
  ``coverage`` of the held-out demos and ``precision`` against all 7 clean demos at their
  spread (pointwise distances), ``mmd`` to the held-out demos (kernel width: the median RMS
  distance between the 7 clean demos), ``spread`` (the samples' RMS spread over the 7 demos'),
  ``ratio`` (``generalisation``: nearest sample over nearest clean training demo, mean of the
  two held-out demos), ``jerk`` (the samples' median mean squared jerk, normalised time);
* for the GANs, training: ``epochs``, ``stopped`` (converged: the balance rule; max_epochs: the
  cap), the early peak of the discriminator's clean accuracy (``peak``, first 50 epochs) and its
  mean over the last 20 epochs (``final``), and ``fit_s``.

The summary prints, per sigma, each variant's mean over shapes of every metric, then each
variant's effect: its paired difference from the default over shapes, averaged per seed, as the
mean and the spread (standard deviation) over seeds; an effect larger than that spread is a
part doing work. Then the default's stop table and the sample metrics against the peers.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from bench_lasa import config, overrides, split, versions

from lfdkit.datasets.lasa import SHAPES, LasaDataset
from lfdkit.filters.resample import resample_demo
from lfdkit.learners.base import Learner
from lfdkit.metrics import modes
from lfdkit.metrics.trajectory import dtw, jerk, mse

N_POINTS = 200
#: Each variant's learner and what it changes in that learner's defaults.
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "gan": ("gan", {}),
    "no-adversarial": ("gan", {"alpha_adversarial": 0.0}),
    "no-dilate": ("gan", {"alpha_dilate": 0.0}),
    "no-jerk": ("gan", {"alpha_jerk": 0.0}),
    "no-r1": ("gan", {"r1": 0.0}),
    "random-pairing": ("gan", {"pairing": "random"}),
    "nearest-pairing": ("gan", {"pairing": "nearest"}),
    "with-template": ("gan", {"template": True}),
    "no-reconstruction": ("gan", {"alpha_reconstruction": 0.0}),
    "with-instance-noise": ("gan", {"instance_noise": 10.0}),
    "gaussian-latent": ("gan", {"latent": "gaussian"}),
    "gan_paper": ("gan_paper", {}),
    "mean": ("mean", {}),
    "promp": ("promp", {}),
}
#: A variant's change with this prefix goes to the Bézier representation, not the learner.
REPRESENTATION = "representation."
#: The default's other estimates, scored from the same fit (reproduction only).
ESTIMATES = ("mode", "zero")
SAMPLE_METRICS = ("coverage", "precision", "mmd", "spread", "ratio", "jerk")
METRICS = ("mse", "dtw", *SAMPLE_METRICS)


def build(variant: str, seed: int) -> Learner:
    from lfdkit.registry import LEARNERS

    learner, changes = VARIANTS[variant]
    changes = {k: v for k, v in changes.items() if not k.startswith(REPRESENTATION)}
    extra = {"progress": False, "seed": seed, **changes} if learner.startswith("gan") else {}
    name = "gan" if learner.startswith("gan") else learner
    return LEARNERS.build(name, config("learner", learner, extra))


def training_set(variant: str, train: Any, seed: int) -> Any:
    """The Bézier training set (seeded) for lfdkit's learners, the noisy demos for ProMP."""
    from lfdkit.registry import REPRESENTATIONS

    if VARIANTS[variant][0] == "promp":
        return train
    changes = {
        key[len(REPRESENTATION) :]: value
        for key, value in VARIANTS[variant][1].items()
        if key.startswith(REPRESENTATION)
    }
    representation = REPRESENTATIONS.build("bezier", config("representation", "bezier", changes))
    return representation.fit(train).training_set(np.random.default_rng(seed))


def score_samples(samples: np.ndarray, clean: list[np.ndarray], n_train: int) -> dict[str, float]:
    held, training = clean[n_train:], clean[:n_train]
    radius = modes.spread(clean)
    return {
        "coverage": modes.coverage(list(samples), held, radius),
        "precision": modes.precision(list(samples), clean, radius),
        "mmd": modes.mmd(list(samples), held, modes.bandwidth(clean)),
        "spread": modes.spread_ratio(list(samples), clean),
        "ratio": float(np.mean(modes.generalisation(list(samples), held, training))),
        "jerk": float(np.median([jerk(s, s) for s in samples])),
    }


def score_trajectory(made: np.ndarray, means: list[np.ndarray], held: list[np.ndarray]) -> dict:
    return {
        "mse": min(mse(made, mean) for mean in means),
        "dtw": float(np.mean([dtw(made, reference) for reference in held])),
    }


def run_task(task: tuple[str, str, float, int, int, dict]) -> list[dict[str, Any]]:
    """One variant fitted on one shape, sigma and seed: its rows (the default's estimates
    too)."""
    import torch

    from lfdkit.discovery import load_plugins

    torch.set_num_threads(1)
    load_plugins()
    variant, shape, sigma, seed, n_samples, variants = task
    VARIANTS.update(variants)  # the worker's copy knows the --define ones too
    train, means, held = split(shape, sigma)
    clean = [resample_demo(d, N_POINTS).positions for d in LasaDataset(shape=shape).load()]
    n_train = len(train)
    started = time.perf_counter()
    learner = build(variant, seed).fit(training_set(variant, train, seed))
    fit_s = time.perf_counter() - started
    samples = learner.sample(shape, n_samples, N_POINTS, seed=seed)
    made = learner.generate(shape, N_POINTS).positions
    row: dict[str, Any] = {"variant": variant, "shape": shape, "sigma": sigma, "seed": seed}
    row.update(score_trajectory(made, means, held), fit_s=fit_s)
    if VARIANTS[variant][0] != "mean":
        row.update(score_samples(samples, clean, n_train))
    rows = [row]
    history = getattr(learner, "history", None)
    if history:
        report = learner.report()
        balance = report["balance"]
        row.update(
            epochs=len(history),
            stopped=report["stopped"],
            peak=balance["peak_clean_accuracy"],
            peak_epoch=balance["peak_epoch"],
            final=balance["final_clean_accuracy"],
        )
    if variant == "gan":
        for kind in ESTIMATES:
            made = learner.estimate(shape, kind, N_POINTS)
            extra = {"variant": f"gan ({kind})", "shape": shape, "sigma": sigma, "seed": seed}
            rows.append({**extra, **score_trajectory(made, means, held)})
    print(
        f"{variant:<20}{shape:<18}sigma {sigma:g} seed {seed}: "
        + " ".join(f"{k} {row[k]:.4g}" for k in METRICS if k in row)
        + f" fit {fit_s:.1f} s"
        + (f" {row['stopped']} @{row['epochs']}" if "epochs" in row else ""),
        flush=True,
    )
    return rows


def mean_of(rows: list[dict[str, Any]], key: str) -> float:
    values = [r[key] for r in rows if key in r]
    return float(np.mean(values)) if values else float("nan")


def summary(rows: list[dict[str, Any]], sigmas: list[float], seeds: list[int]) -> None:
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    for sigma in sigmas:
        at = [r for r in rows if r["sigma"] == sigma]
        print(f"\nsigma {sigma:g}: means over shapes and seeds")
        print(f"{'variant':<20}" + "".join(f"{m:>11}" for m in METRICS) + f"{'fit s':>8}")
        for v in variants:
            chosen = [r for r in at if r["variant"] == v]
            cells = "".join(f"{mean_of(chosen, m):>11.4g}" for m in METRICS)
            print(f"{v:<20}{cells}{mean_of(chosen, 'fit_s'):>8.1f}")
        print(
            f"\nsigma {sigma:g}: effect of each variant, paired difference from the default "
            "(variant - gan) averaged over shapes: mean +- spread over seeds"
        )
        print(f"{'variant':<20}" + "".join(f"{m:>19}" for m in METRICS))
        base = {(r["shape"], r["seed"]): r for r in at if r["variant"] == "gan"}
        for v in variants:
            if v == "gan":
                continue
            cells = []
            for m in METRICS:
                per_seed = []
                for seed in seeds:
                    diffs = [
                        r[m] - base[(r["shape"], seed)][m]
                        for r in at
                        if r["variant"] == v
                        and r["seed"] == seed
                        and m in r
                        and (r["shape"], seed) in base
                        and m in base[(r["shape"], seed)]
                    ]
                    if diffs:
                        per_seed.append(np.mean(diffs))
                if len(per_seed) > 1:
                    cells.append(f"{np.mean(per_seed):>+10.3g} +-{np.std(per_seed):<6.2g}")
                else:  # one seed: no spread to show
                    cells.append(f"{np.mean(per_seed):>+10.3g} (1 seed)" if per_seed else " " * 19)
            print(f"{v:<20}" + "".join(cells))
    gan = [r for r in rows if r["variant"] == "gan" and "epochs" in r]
    if gan:
        print("\nthe default's stop, per shape (epoch: mean over sigmas and seeds)")
        for shape in dict.fromkeys(r["shape"] for r in gan):
            chosen = [r for r in gan if r["shape"] == shape]
            ways = {s: sum(r["stopped"] == s for r in chosen) for s in ("converged", "max_epochs")}
            print(
                f"  {shape:<18} epoch {mean_of(chosen, 'epochs'):6.1f}  by the rule "
                f"{ways['converged']}/{len(chosen)}, cap {ways['max_epochs']}/{len(chosen)}  "
                f"peak clean acc {mean_of(chosen, 'peak'):.2f}  final {mean_of(chosen, 'final'):.2f}"
            )
        ruled = np.mean([r["stopped"] == "converged" for r in gan])
        floor = np.mean([r["epochs"] == 50 for r in gan])
        separated = np.mean([r["peak"] >= 0.65 for r in gan])
        balanced = np.mean([abs(r["final"] - 0.5) <= 0.1 for r in gan])
        print(
            f"  {len(gan)} fits: by the rule {100 * ruled:.0f}% (at the floor {100 * floor:.0f}%), "
            f"clean accuracy >= 0.65 early {100 * separated:.0f}%, final within 0.1 of 0.5 "
            f"{100 * balanced:.0f}%; epochs median {np.median([r['epochs'] for r in gan]):.0f}"
        )
    for sigma in sigmas:
        at = [r for r in rows if r["sigma"] == sigma]
        ratios = {
            v: [
                np.mean([r["ratio"] for r in at if r["variant"] == v and r["shape"] == s])
                for s in dict.fromkeys(r["shape"] for r in at if r["variant"] == v)
            ]
            for v in variants
            if any("ratio" in r for r in at if r["variant"] == v)
        }
        print(f"\nsigma {sigma:g}: samples, over shapes (per shape: the mean over seeds)")
        for v, values in ratios.items():
            chosen = [r for r in at if r["variant"] == v]
            per_shape = {
                key: [
                    np.mean([r[key] for r in chosen if r["shape"] == s])
                    for s in dict.fromkeys(r["shape"] for r in chosen)
                ]
                for key in ("coverage", "precision")
            }
            print(
                f"  {v:<20} ratio median {np.median(values):.3f}  mmd {mean_of(chosen, 'mmd'):.3f}"
                f"  spread {mean_of(chosen, 'spread'):.2f}  coverage min {min(per_shape['coverage']):.2f}"
                f"  precision min {min(per_shape['precision']):.2f}"
                f" (>= 0.9 on {sum(c >= 0.9 for c in per_shape['coverage'])} / "
                f"{sum(p >= 0.9 for p in per_shape['precision'])} of {len(values)} shapes)"
            )


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shapes", nargs="*", default=list(SHAPES), choices=SHAPES)
    parser.add_argument("--sigmas", nargs="*", type=float, default=[0.0, 1.0, 2.0])
    parser.add_argument("--seeds", nargs="*", type=int, default=[0, 1, 2])
    parser.add_argument("--variants", nargs="*", default=None, help=f"of {list(VARIANTS)}")
    parser.add_argument(
        "--define",
        nargs="*",
        default=[],
        metavar="NAME:KEY=VALUE,...",
        help="more variants of the default GAN, e.g. 'beta05:beta=0.5' (scored with the rest); "
        "a key 'representation.KEY' changes the Bezier training set, e.g. "
        "'noaug:representation.n_augment=0'",
    )
    parser.add_argument("--samples", type=int, default=50)
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (1 thread each)")
    parser.add_argument("--json", help="write every row to this JSON file (as they come)")
    parser.add_argument("--load", nargs="*", default=[], help="rows from earlier --json files")
    args = parser.parse_args(argv)
    for item in args.define:
        name, _, changes = item.partition(":")
        VARIANTS[name] = ("gan", overrides(changes.split(",")))
    if args.variants is None:
        args.variants = list(VARIANTS)
    print(f"machine: {platform.machine()} {platform.processor()}, {os.cpu_count()} CPUs")
    print(f"python {platform.python_version()}; {versions()}; {args.jobs} jobs")
    loaded: dict[tuple, dict[str, Any]] = {}
    for path in args.load:  # a row given twice counts once (the last file's)
        with open(path) as handle:
            loaded.update(
                {(r["variant"], r["shape"], r["sigma"], r["seed"]): r for r in json.load(handle)}
            )
    rows: list[dict[str, Any]] = list(loaded.values())
    done = set(loaded)
    # Variant by variant (in the order given), so a long run's first variants finish first.
    tasks = [
        (v, shape, sigma, seed, args.samples, VARIANTS)
        for v in args.variants
        for seed in args.seeds
        for sigma in args.sigmas
        for shape in args.shapes
        if (v, shape, sigma, seed) not in done
    ]
    started = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        for found in pool.map(run_task, tasks):
            rows += found
            if args.json:
                with open(args.json, "w") as handle:
                    json.dump(rows, handle)
    print(f"\n{len(tasks)} fits in {time.perf_counter() - started:.0f} s")
    wanted = [
        r
        for r in rows
        if r["shape"] in args.shapes and r["sigma"] in args.sigmas and r["seed"] in args.seeds
    ]
    summary(wanted, args.sigmas, args.seeds)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
