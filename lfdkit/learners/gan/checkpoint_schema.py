"""The structure of the GAN's checkpoints, checked before anything in them is used.

A checkpoint that was truncated is caught where it is read; one that was hand-edited, or
written by other code, reads fine and then breaks deep inside torch (a missing key, a list
where a mapping belongs, weights of other shapes, an RNG state of the wrong size). The
schemas below describe every key the learner reads, and :func:`validate_learner`,
:func:`validate_weights` and :func:`validate_training` raise one
:class:`~lfdkit.errors.CheckpointError` naming the file and the dotted key at fault.

Three files: the finished learner's ``learner.json`` (:data:`LEARNER_META`) and ``gan.pt``
(generator and discriminator weights, shapes from the networks the metadata describes), and
the training checkpoint ``checkpoint/last.pt`` (:data:`TRAINING`: metadata, the networks,
their moving average, both Adam optimisers, the loss history and torch's random state).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from lfdkit.errors import CheckpointError, LfdError

#: A check of one value: ``None`` when it is good, else what is wrong ("is missing ...").
Check = Callable[[Any], "str | None"]
#: key -> check, or key -> nested schema; a key whose check is wrapped in :func:`optional`
#: may be absent.
Schema = Mapping[str, Any]


class _Optional:
    def __init__(self, check: Check) -> None:
        self.check = check


def optional(check: Check) -> _Optional:
    """``check`` for a key that may be absent (or ``null``)."""
    return _Optional(check)


def _real(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def finite(value: Any) -> str | None:
    return (
        None
        if _real(value) and math.isfinite(value)
        else f"should be a finite number, got {value!r}"
    )


def positive(value: Any) -> str | None:
    return (
        None
        if _real(value) and math.isfinite(value) and value > 0
        else (f"should be a finite number > 0, got {value!r}")
    )


def integer(minimum: int) -> Check:
    def check(value: Any) -> str | None:
        good = isinstance(value, int) and not isinstance(value, bool) and value >= minimum
        return None if good else f"should be an integer >= {minimum}, got {value!r}"

    return check


def text(value: Any) -> str | None:
    return None if isinstance(value, str) else f"should be a string, got {type(value).__name__}"


def list_of(check: Check) -> Check:
    def inner(value: Any) -> str | None:
        if not isinstance(value, list):
            return f"should be a list, got {type(value).__name__}"
        for index, element in enumerate(value):
            problem = check(element)
            if problem:
                return f"[{index}] {problem}"
        return None

    return inner


def label(value: Any) -> str | None:
    return (
        None
        if value is None or isinstance(value, str)
        else f"should be a string or null, got {value!r}"
    )


def mapping(value: Any) -> str | None:
    return None if isinstance(value, dict) else f"should be a mapping, got {type(value).__name__}"


#: GAN parameters added after checkpoints were first written, with the value every checkpoint
#: written before them was trained with (a missing key loads as that, not today's default).
ADDED_LATER: dict[str, Any] = {
    "pairing": "random",
    "latent_draws": 8,
    "latent": "gaussian",
    "temperature": 1.0,
    "r1": 0.0,
    "mixture_noise": 0.075,
    # Learners written before the estimate existed generated the generator at latent vector 0.
    "estimate": "zero",
    "estimate_draws": 1024,
}
#: GAN parameters that older checkpoints hold and today's learner no longer has (they shaped
#: training only, so a finished learner that has them still generates as it was trained to).
REMOVED = frozenset({"mean_dilate"})


def upgraded(params: dict[str, Any]) -> dict[str, Any]:
    """A checkpoint's GAN parameters as today's learner takes them: :data:`ADDED_LATER` filled
    in with the values they were trained with, :data:`REMOVED` dropped."""
    return {**ADDED_LATER, **{k: v for k, v in params.items() if k not in REMOVED}}


def gan_params(value: Any) -> str | None:
    """Every field of the GAN learner's config, each valid (as the registry checks a config's)."""
    from lfdkit.learners.gan.config import GanConfig
    from lfdkit.registry import LEARNERS

    if not isinstance(value, dict):
        return f"should be a mapping, got {type(value).__name__}"
    expected = [f.name for f in dataclasses.fields(GanConfig)]
    missing = [k for k in expected if k not in value and k not in ADDED_LATER]
    extra = sorted(set(value) - set(expected) - REMOVED)
    if missing or extra:
        return f"should hold the GAN's parameters: {missing} missing, {extra} unknown"
    try:
        LEARNERS.build("gan", upgraded(value))
    except LfdError as err:
        return f"holds a bad value ({err})"
    return None


def tensor(dtype: str | None = None, numel: Callable[[], int] | None = None) -> Check:
    """A torch tensor (of ``dtype``, e.g. ``"uint8"``, with ``numel()`` elements)."""

    def check(value: Any) -> str | None:
        import torch

        if not isinstance(value, torch.Tensor):
            return f"should be a tensor, got {type(value).__name__}"
        if dtype is not None and value.dtype != getattr(torch, dtype):
            return f"should be a {dtype} tensor, got {value.dtype}"
        if numel is not None and value.numel() != numel():
            return f"should have {numel()} elements, got {value.numel()}"
        return None

    return check


def _rng_size() -> int:
    import torch

    return torch.get_rng_state().numel()


def _walk(data: Any, schema: Schema, prefix: str = "") -> tuple[str, str] | None:
    """``(dotted key, problem)`` of the first value of ``data`` that breaks ``schema``."""
    if not isinstance(data, dict):
        return prefix.rstrip(
            "."
        ) or "(top level)", f"should be a mapping, got {type(data).__name__}"
    for key, check in schema.items():
        dotted = f"{prefix}{key}"
        if key not in data or (isinstance(check, _Optional) and data[key] is None):
            if isinstance(check, _Optional):
                continue
            return dotted, "is missing"
        if isinstance(check, Mapping):
            found = _walk(data[key], check, f"{dotted}.")
            if found:
                return found
            continue
        problem = (check.check if isinstance(check, _Optional) else check)(data[key])
        if problem:
            return dotted, problem
    return None


def damaged(path: Path, what: str, key: str, problem: str) -> CheckpointError:
    """The error for ``key`` of the checkpoint ``path``: ``"<what> <path> is damaged: ..."``."""
    return CheckpointError(
        f"{what} {path} is damaged: key '{key}' {problem}; it was edited or written by other "
        "code: use an untouched copy or train again"
    )


def validate(data: Any, schema: Schema, path: Path, what: str) -> None:
    """Raise :class:`CheckpointError` naming ``path`` and the key unless ``data`` fits
    ``schema``."""
    found = _walk(data, schema)
    if found:
        raise damaged(path, what, *found)


def _same_lengths(
    meta: dict[str, Any],
    params: dict[str, Any],
    labels: list[Any],
    path: Path,
    what: str,
    prefix: str,
) -> None:
    """Each class is named once, the per-class lists have one entry per class, the centre one
    coordinate per dim, and each class's output length fits in memory (the resampling matrix
    to it is ``(points, n_points)`` float64)."""
    n_labels = len(labels)
    if len(set(labels)) != n_labels:
        raise damaged(path, what, "labels", f"names a class twice: {labels}")
    for key in ("durations", "output_points"):
        if len(meta[key]) != n_labels:
            raise damaged(
                path, what, f"{prefix}{key}", f"has {len(meta[key])} entries for {n_labels} labels"
            )
    if len(meta["centre"]) != meta["n_dims"]:
        raise damaged(
            path,
            what,
            f"{prefix}centre",
            f"has {len(meta['centre'])} coordinates for n_dims={meta['n_dims']}",
        )
    from lfdkit.budget import FLOAT64, available_memory, gib

    limit, internal = available_memory(), int(params.get("n_points", 0))
    for index, points in enumerate(meta["output_points"]):
        n_bytes = FLOAT64 * float(points) * (internal + 4 * meta["n_dims"])
        if n_bytes > limit:
            raise damaged(
                path,
                what,
                f"{prefix}output_points",
                f"[{index}] = {points} points would take {gib(n_bytes)} to generate, more than "
                f"the {gib(limit)} available",
            )


#: The normalisation and sizes :class:`~lfdkit.learners.gan.learner.GanLearner` keeps.
META = {
    "units": text,
    "durations": list_of(positive),
    "output_points": list_of(integer(2)),
    "centre": list_of(finite),
    "scale": positive,
    "n_dims": integer(1),
}
#: ``learner.json`` of a finished learner.
LEARNER_META = {
    "learner": text,
    "params": gan_params,
    "labels": list_of(label),
    **META,
    "training": optional(mapping),
}
#: A state dict of one optimiser.
OPTIMISER = {"state": mapping, "param_groups": list_of(mapping)}
#: ``checkpoint/last.pt``, the training checkpoint.
TRAINING = {
    "format": text,
    "status": text,
    "params": gan_params,
    "labels": list_of(label),
    "data_sha1": text,
    "meta": META,
    "snapshot": {
        "epoch": integer(0),
        "trainer": {
            "G": mapping,
            "ema": mapping,
            "D": mapping,
            "opt_g": OPTIMISER,
            "opt_d": OPTIMISER,
        },
        "history": list_of(mapping),
        "reference": optional(finite),
        "seconds": finite,
        "rng": tensor("uint8", _rng_size),
        "cuda_rng": optional(tensor("uint8")),
        "stopped": optional(text),
        "message": optional(text),
    },
}


def _networks(params: dict[str, Any], n_classes: int, n_dims: int) -> dict[str, Any]:
    """The generator and discriminator ``params`` describe, built on torch's ``meta`` device
    (shapes only, no memory)."""
    import torch

    from lfdkit.learners.gan.networks import Discriminator, Generator

    p = params
    with torch.device("meta"):
        generator = Generator(
            n_classes, p["latent_dim"], p["n_points"], n_dims, p["width"], p["depth"]
        )
        discriminator = Discriminator(n_classes, p["n_points"], n_dims, p["width"], p["depth"])
    return {"generator": generator, "discriminator": discriminator}


def _network_shapes(
    params: dict[str, Any], n_classes: int, n_dims: int
) -> dict[str, dict[str, tuple[int, ...]]]:
    """State-dict shapes (parameters and buffers) of the networks ``params`` describe."""
    return {
        name: {key: tuple(value.shape) for key, value in net.state_dict().items()}
        for name, net in _networks(params, n_classes, n_dims).items()
    }


def _parameter_shapes(
    params: dict[str, Any], n_classes: int, n_dims: int
) -> dict[str, list[tuple[int, ...]]]:
    """Shapes of the trained parameters (what the optimisers hold), in order, per network."""
    return {
        name: [tuple(value.shape) for value in net.parameters()]
        for name, net in _networks(params, n_classes, n_dims).items()
    }


def _weights_fit(
    weights: dict[str, Any], expected: dict[str, tuple[int, ...]], key: str, path: Path, what: str
) -> None:
    """``weights`` (a state dict) holds exactly the tensors ``expected``, of those shapes
    (an averaged model's ``n_averaged`` counter aside)."""
    for name, shape in expected.items():
        if name not in weights:
            raise damaged(path, what, f"{key}.{name}", "is missing")
        found = weights[name]
        problem = tensor()(found)
        if problem is None and tuple(found.shape) != shape:
            problem = f"has shape {tuple(found.shape)}, the networks need {shape}"
        if problem is None and found.is_floating_point() and not bool(found.isfinite().all()):
            problem = "holds NaN or inf values"
        if problem:
            raise damaged(path, what, f"{key}.{name}", problem)
    extra = sorted(set(weights) - set(expected))
    if extra:
        raise damaged(path, what, key, f"holds tensors the networks lack: {extra[:3]}")


def _optimiser_fits(
    state: dict[str, Any], shapes: list[tuple[int, ...]], key: str, path: Path, what: str
) -> None:
    """An Adam state dict for parameters of ``shapes``: groups naming each once, in order,
    and per parameter a step and moments of its shape."""
    indices = [i for group in state["param_groups"] for i in (group.get("params") or [])]
    if indices != list(range(len(shapes))):
        raise damaged(
            path,
            what,
            f"{key}.param_groups",
            f"name parameters {indices[:6]}, the networks have {len(shapes)}",
        )
    moments = {"step": tensor(), "exp_avg": tensor(), "exp_avg_sq": tensor()}
    for index, entry in state["state"].items():
        where = f"{key}.state.{index}"
        if not isinstance(index, int) or not 0 <= index < len(shapes):
            raise damaged(path, what, where, "is no parameter of the networks")
        validate(entry, moments, path, f"{what} ({where})")
        for moment in ("exp_avg", "exp_avg_sq"):
            if tuple(entry[moment].shape) != shapes[index]:
                raise damaged(
                    path,
                    what,
                    f"{where}.{moment}",
                    f"has shape {tuple(entry[moment].shape)}, the parameter {shapes[index]}",
                )


def validate_learner(meta: Any, path: Path) -> None:
    """``learner.json`` (``meta``, read from ``path``) fits :data:`LEARNER_META`."""
    what = "GAN checkpoint metadata"
    other = meta.get("learner", "gan") if isinstance(meta, dict) else "gan"
    if other != "gan":
        raise CheckpointError(
            f"checkpoint {path.parent} holds learner '{other}', not 'gan'; load it with "
            f"learner={other}"
        )
    validate(meta, LEARNER_META, path, what)
    _same_lengths(meta, meta["params"], meta["labels"], path, what, "")


def validate_weights(weights: Any, meta: dict[str, Any], path: Path) -> None:
    """``gan.pt`` (``weights``, read from ``path``) holds the networks that ``meta`` (a
    validated ``learner.json``) describes."""
    what = "GAN weights"
    validate(weights, {"generator": mapping, "discriminator": mapping}, path, what)
    shapes = _network_shapes(meta["params"], len(meta["labels"]), meta["n_dims"])
    for name, expected in shapes.items():
        _weights_fit(weights[name], expected, name, path, what)


def validate_training(payload: Any, path: Path) -> None:
    """The training checkpoint ``payload`` (read from ``path``) fits :data:`TRAINING`, and its
    networks and optimisers have the shapes its parameters describe."""
    what = "GAN training checkpoint"
    validate(payload, TRAINING, path, what)
    _same_lengths(payload["meta"], payload["params"], payload["labels"], path, what, "meta.")
    shapes = _network_shapes(payload["params"], len(payload["labels"]), payload["meta"]["n_dims"])
    trainer = payload["snapshot"]["trainer"]
    _weights_fit(trainer["G"], shapes["generator"], "snapshot.trainer.G", path, what)
    _weights_fit(trainer["D"], shapes["discriminator"], "snapshot.trainer.D", path, what)
    _weights_fit(trainer["ema"], shapes["generator"], "snapshot.trainer.ema", path, what)
    trained = _parameter_shapes(
        payload["params"], len(payload["labels"]), payload["meta"]["n_dims"]
    )
    for optimiser, network in (("opt_g", "generator"), ("opt_d", "discriminator")):
        where = f"snapshot.trainer.{optimiser}"
        _optimiser_fits(trainer[optimiser], trained[network], where, path, what)
