"""Issue 12's protocol: every learner on LASA shapes, noisy training demos, clean references.

    OMP_NUM_THREADS=1 python benchmarks/bench_lasa.py [--shapes Sshape GShape] [--sigmas 0 1 2]
        [--methods gan mean promp dmp gmr pointwise] [--swapped] [--gan KEY=VALUE ...]
        [--bezier KEY=VALUE ...]

For each shape the 7 demonstrations are resampled by time to 200 points (dataset units). The
first 5 train, with Gaussian noise of standard deviation sigma (dataset units, one seed per
shape and sigma) added to them only; the last 2 are held out. Each method is fitted once per
shape and sigma and generates one 200-point trajectory, scored by

* ``MSE``: mean squared distance to the pointwise mean of the 5 *clean* training demos (how well
  it denoises without moving the timing); for the 4 ``Multi_Models`` shapes, to the mean of the
  path (:func:`paths`) it is nearest to, since the average of their paths is a path nobody drew;
* ``DTW``: the mean DTW distance (sqrt of the accumulated squared costs, the ``dtw`` metric) to
  the 2 held-out clean demos (how well it reproduces a shape nobody gave it);
* ``fit s``: wall time of the fit, representation included.

Methods: ``gan`` and ``mean`` are lfdkit's learners on its Bezier representation (their
config dataclasses' defaults and ``representation=bezier``'s, the training set with
its augmented copies); ``promp``, ``dmp`` and ``gmr`` get the noisy resampled demos, as their
libraries expect, with lfdkit's default configs; ``pointwise`` is the pointwise mean of the
noisy demos. ``--swapped`` adds every learner on the other input (``promp+bezier``, ...,
``gan+raw``, ``mean+raw``), as table1 does: what the representation contributes, and what the
learner does without it. The table at the end averages over shapes per sigma and gives each method's ratio
to the best of the peers (``promp``, ``dmp``, ``gmr``, ``pointwise``) on that metric. For the
GAN it also prints how often training stopped by the discriminator-balance rule and its final
clean accuracy, and the latency of one 1000-point ``generate()``. ``--joint`` adds ``gan-joint``: one
GAN holding every shape of ``--shapes`` (one class each) per sigma, scored per shape; its fit
time is that of the whole training.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from typing import Any

import numpy as np
import yaml

from lfdkit.config import compose
from lfdkit.datasets.lasa import SHAPES, LasaDataset
from lfdkit.discovery import load_plugins
from lfdkit.filters.resample import resample_demo
from lfdkit.learners.base import Learner
from lfdkit.metrics.trajectory import dtw, mse
from lfdkit.registry import LEARNERS, REPRESENTATIONS
from lfdkit.types import DemoSet

N_POINTS, N_TRAIN = 200, 5
PEERS = ("promp", "dmp", "gmr", "pointwise")
METHODS = ("gan", "mean", *PEERS)
#: Every learner on the other input (``--swapped``): the baselines on the Bezier training set,
#: lfdkit's learners on the noisy resampled demos.
SWAPPED = ("promp+bezier", "dmp+bezier", "gmr+bezier", "gan+raw", "mean+raw")


def overrides(items: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` items as a dict, values read as YAML (and ``1e-3``, which YAML 1.1 reads
    as a string, as a number)."""
    return {key: _value(value) for key, _, value in (i.partition("=") for i in items)}


def _value(text: str) -> Any:
    value = yaml.safe_load(text)
    try:
        return float(value) if isinstance(value, str) else value
    except ValueError:
        return value


def config(group: str, name: str, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``<group>=<name>`` config node as Hydra composes it (presets included), without
    the keys that are not plugin parameters."""
    from omegaconf import OmegaConf

    node = OmegaConf.to_container(compose([f"{group}={name}"])[group], resolve=True)
    assert isinstance(node, dict)
    return {**{k: v for k, v in node.items() if k != "name"}, **(extra or {})}


def fit(method: str, train: DemoSet, args: argparse.Namespace, seed: int) -> Learner:
    """``method`` fitted on the noisy training demos ``train``: on the Bezier training set for
    lfdkit's learners and ``+bezier``, on ``train`` itself for the baselines and ``+raw``."""
    if method == "pointwise":
        return LEARNERS.build("mean", {}).fit(train)
    learner, _, swapped = method.partition("+")
    bezier = swapped == "bezier" or (learner in ("gan", "mean") and swapped != "raw")
    training = train
    if bezier:
        representation = REPRESENTATIONS.build(
            "bezier", config("representation", "bezier", args.bezier)
        )
        representation.fit(train)
        training = representation.training_set(np.random.default_rng(seed))
    extra = {"progress": False, **args.gan} if learner == "gan" else {}
    return LEARNERS.build(learner, config("learner", learner, extra)).fit(training)


#: ``--validation``: tune_gan's split (train on demos 0-2, score on 3-4; 5-6 never loaded).
VALIDATION = (3, 5)


def paths(clean: list[np.ndarray]) -> list[list[int]]:
    """Groups of the clean demos drawn along one path: single linkage on their pointwise
    distances, cut below the first merge more than 4 times as far as the one before it (one
    group when there is none). On LASA it finds the 2-3 paths of each ``Multi_Models`` shape."""
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import squareform

    from lfdkit.metrics.modes import distances

    between = distances(clean, clean)
    tree = linkage(squareform((between + between.T) / 2, checks=False), "single")
    heights = tree[:, 2]
    jumps = [k for k in range(1, len(heights)) if heights[k] > 4 * heights[k - 1]]
    if not jumps:
        return [list(range(len(clean)))]
    labels = fcluster(tree, heights[jumps[0] - 1], "distance")
    return [[i for i in range(len(clean)) if labels[i] == g] for g in sorted(set(labels))]


def split(
    shape: str, sigma: float, validation: bool = False
) -> tuple[DemoSet, list[np.ndarray], list[np.ndarray]]:
    """The noisy training demos, what ``MSE`` is scored against and the clean held-out demos of
    ``shape`` (with ``validation``, tune_gan's split instead). The ``MSE`` references are the
    clean training demos' pointwise mean, or, for the 4 ``Multi_Models`` shapes (drawn along
    several paths, whose average nobody drew), one such mean per path (:func:`paths`) that has
    training demos: a trajectory is scored against the one it is nearest to."""
    n_train, n_end = VALIDATION if validation else (N_TRAIN, 0)
    dataset = (
        LasaDataset(shape=shape, demos=list(range(n_end))) if n_end else LasaDataset(shape=shape)
    )
    clean = [resample_demo(d, N_POINTS) for d in dataset.load()]
    rng = np.random.default_rng([SHAPES.index(shape), int(round(10 * sigma))])
    noisy = [d.with_positions(d.positions + rng.normal(0, sigma, d.positions.shape)) for d in clean]
    positions = [d.positions for d in clean]
    groups = paths(positions) if shape.startswith("Multi_Models") else [list(range(len(clean)))]
    kept = [[i for i in group if i < n_train] for group in groups]
    means = [np.mean([positions[i] for i in group], axis=0) for group in kept if group]
    return DemoSet(tuple(noisy[:n_train]), "lasa"), means, positions[n_train:]


def score(
    learner: Learner, shape: str, sigma: float, method: str, fit_s: float, data: tuple
) -> dict[str, Any]:
    """One row: the learner's trajectory of ``shape`` against the clean references."""
    _, means, held_out = data
    made = learner.generate(shape, n_points=N_POINTS).positions
    row = {
        "shape": shape,
        "sigma": sigma,
        "method": method,
        "mse": min(mse(made, mean) for mean in means),
        "dtw": float(np.mean([dtw(made, reference) for reference in held_out])),
        "fit_s": fit_s,
    }
    if method.startswith("gan"):
        report = learner.report()
        final = report.get("final", {})
        row.update(
            stopped=report["stopped"],
            epochs=report["epochs"],
            d_accuracy=final.get("clean_accuracy", final.get("d_accuracy", float("nan"))),
        )
    print(
        f"{shape:<18}{sigma:>4g}  {method:<10}MSE {row['mse']:9.4f}  DTW {row['dtw']:8.3f}  "
        f"fit {fit_s:6.2f} s"
        + (
            f"  {row['stopped']} after {row['epochs']} epochs, D acc {row['d_accuracy']:.2f}"
            if method.startswith("gan")
            else ""
        ),
        flush=True,
    )
    return row


def run_one(
    shape: str, sigma: float, methods: list[str], args: argparse.Namespace
) -> list[dict[str, Any]]:
    data = split(shape, sigma, args.validation)
    rows = []
    for method in methods:
        started = time.perf_counter()
        learner = fit(method, data[0], args, seed=0)
        rows.append(score(learner, shape, sigma, method, time.perf_counter() - started, data))
    return rows


def run_joint(shapes: list[str], sigma: float, args: argparse.Namespace) -> list[dict[str, Any]]:
    """One GAN for all ``shapes`` (one class each), scored per shape like the others; its
    ``fit_s`` is the whole training's time."""
    data = {shape: split(shape, sigma, args.validation) for shape in shapes}
    train = DemoSet(tuple(d for shape in shapes for d in data[shape][0]), "lasa")
    started = time.perf_counter()
    learner = fit("gan", train, args, seed=0)
    fit_s = time.perf_counter() - started
    return [score(learner, s, sigma, "gan-joint", fit_s, data[s]) for s in shapes]


def ratio(value: float, best: float) -> str:
    return f"{value / best:6.2f}x" if best > 0 else "   n/a "


def summary(rows: list[dict[str, Any]], methods: list[str], sigmas: list[float]) -> None:
    peers = [m for m in methods if m in PEERS]
    for metric, title in (
        ("mse", "MSE vs clean mean"),
        ("dtw", "held-out DTW"),
        ("fit_s", "fit s"),
    ):
        print(f"\n{title} (mean over shapes; ratio to the best peer)")
        print(f"{'method':<12}" + "".join(f"{'sigma ' + format(s, 'g'):>22}" for s in sigmas))
        means = {
            (m, s): float(
                np.mean([r[metric] for r in rows if r["method"] == m and r["sigma"] == s])
            )
            for m in methods
            for s in sigmas
        }
        best = {s: min((means[(p, s)] for p in peers), default=float("nan")) for s in sigmas}
        for m in methods:
            cells = "".join(
                f"{means[(m, s)]:>13.4g} ({ratio(means[(m, s)], best[s])})" for s in sigmas
            )
            print(f"{m:<12}{cells}")
    for name in ("gan", "gan-joint"):
        gan_summary([r for r in rows if r["method"] == name], name)


def gan_summary(gan: list[dict[str, Any]], name: str) -> None:
    """How the GAN rows of ``name`` stopped (a joint model counts once per shape)."""
    if gan:
        stopped = np.mean([r["stopped"] == "converged" for r in gan])
        balanced = np.mean([abs(r["d_accuracy"] - 0.5) <= 0.1 for r in gan])
        print(
            f"\n{name}: stopped by the balance rule in {100 * stopped:.0f}% of {len(gan)} fits; final "
            f"D accuracy within 0.1 of 0.5 in {100 * balanced:.0f}%; epochs median "
            f"{np.median([r['epochs'] for r in gan]):.0f}"
        )


def generation_latency(learner: Learner, label: str, calls: int = 2000) -> tuple[float, float]:
    """Median and p99 of one 1000-point ``generate()`` in ms."""
    call: Callable[[], object] = lambda: learner.generate(label, n_points=1000)  # noqa: E731
    call()
    durations = []
    for _ in range(calls):
        started = time.perf_counter()
        call()
        durations.append(time.perf_counter() - started)
    return 1000 * float(np.median(durations)), 1000 * float(np.percentile(durations, 99))


def versions() -> str:
    found = []
    for name in ("numpy", "scipy", "torch", "movement_primitives", "gmr"):
        try:
            found.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            continue
    return ", ".join(found)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shapes", nargs="*", default=list(SHAPES), choices=SHAPES)
    parser.add_argument("--sigmas", nargs="*", type=float, default=[0.0, 1.0, 2.0])
    parser.add_argument("--methods", nargs="*", default=list(METHODS), choices=METHODS + SWAPPED)
    parser.add_argument(
        "--swapped", action="store_true", help=f"also every learner on the other input: {SWAPPED}"
    )
    parser.add_argument("--gan", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--bezier", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument(
        "--joint", action="store_true", help="also one GAN holding every shape (gan-joint)"
    )
    parser.add_argument(
        "--validation",
        action="store_true",
        help="tune_gan's split: train on demos 0-2 and score on 3-4 (for choosing parameters; "
        "5-6, the test split, are not loaded)",
    )
    parser.add_argument("--json", help="also write every row to this JSON file")
    args = parser.parse_args(argv)
    args.gan, args.bezier = overrides(args.gan), overrides(args.bezier)
    if args.swapped:
        args.methods += [m for m in SWAPPED if m not in args.methods]
    load_plugins()
    print(f"machine: {platform.machine()} {platform.processor()}, {os.cpu_count()} CPUs")
    print(f"python {platform.python_version()}; {versions()}")
    print(
        f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}; gan {args.gan}; bezier {args.bezier}"
    )
    rows = []
    for shape in args.shapes:
        for sigma in args.sigmas:
            rows += run_one(shape, sigma, args.methods, args)
    methods = list(args.methods)
    if args.joint:
        for sigma in args.sigmas:
            rows += run_joint(args.shapes, sigma, args)
        methods.append("gan-joint")
    summary(rows, methods, args.sigmas)
    if "gan" in args.methods:
        shape = args.shapes[0]
        clean = DemoSet(tuple(resample_demo(d, N_POINTS) for d in LasaDataset(shape=shape).load()))
        print("\none 1000-point generate() (target for the gan: 0.05 ms on an idle core)")
        gan_ms = None
        for method in ("gan", "promp", "mean"):
            median, p99 = generation_latency(fit(method, clean, args, seed=0), shape)
            gan_ms = gan_ms or median
            print(
                f"  {method:<8}median {median:.4f} ms  p99 {p99:.4f} ms  ({median / gan_ms:.2f}x gan)"
            )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
