"""Reading learner checkpoints safely, shared by every learner that stores arrays.

A checkpoint folder holds ``learner.json`` (the learner's name, constructor parameters, labels,
units, library version) and ``.npz`` arrays. :func:`read_meta`, :func:`read_arrays` and
:func:`check_params` turn a truncated, incomplete or foreign checkpoint into one
:class:`CheckpointError` naming the file; :func:`library_version` records which release of a
library (movement-primitives, gmr) a model or a generaliser came from.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.archive import read_npz
from lfdkit.config import override
from lfdkit.errors import CheckpointError
from lfdkit.reading import read_json


def _plugins_of_run(run_dir: Path) -> str:
    """`` 'plugins=[a.py,b.py]'`` for a run dir whose config lists plugins (a plugin learner's
    checkpoint is loaded only once its plugin is), else ``""``."""
    import shlex

    from lfdkit.config import plugin_entries
    from lfdkit.reading import read_yaml

    try:
        entries = plugin_entries(read_yaml(run_dir / "config.yaml"))
    except Exception:  # no run dir around the learner folder, or not a config: no hint
        return ""
    return f" {shlex.quote('plugins=[' + ','.join(entries) + ']')}" if entries else ""


def library_version(distribution: str) -> str:
    """``"<distribution> <version>"`` of an installed package, e.g. ``"gmr 2.0.3"``."""
    try:
        return f"{distribution} {version(distribution)}"
    except PackageNotFoundError:
        return f"{distribution} (version unknown)"


META_FILE = "learner.json"
RETRAIN = "re-run the training run that wrote it, or train anew without checkpoint.load"


def read_meta(
    path: Path, learner: str, required: dict[str, type | tuple[type, ...]]
) -> dict[str, Any]:
    """``learner.json`` of the checkpoint folder ``path``, written by learner ``learner``.

    Args:
        required: keys the file must hold and their JSON types.

    Raises:
        CheckpointError: naming the folder or file, when the folder or file is missing, the
            file is not JSON, was written by another learner or lacks a key.
    """
    path = Path(path)
    meta_file = path / META_FILE
    if not path.is_dir():
        raise CheckpointError(
            f"checkpoint folder {path} does not exist; point checkpoint.load at the "
            "learner/ folder of a finished run (outputs/<run>/learner)"
        )
    if not meta_file.exists():
        nested = path / "learner" / META_FILE
        hint = (
            f"did you mean {nested.parent}?"
            if nested.is_file()
            else "point checkpoint.load at the learner/ folder of a finished run "
            "(outputs/<run>/learner)"
        )
        raise CheckpointError(f"checkpoint file {meta_file} is missing; {hint}")
    try:
        meta = read_json(meta_file)
    except (OSError, ValueError) as err:
        raise CheckpointError(
            f"checkpoint file {meta_file} cannot be read ({type(err).__name__}: {err}); it is "
            f"truncated or corrupt: {RETRAIN}"
        ) from err
    if not isinstance(meta, dict) or "learner" not in meta:
        raise CheckpointError(
            f"{meta_file} is not an lfdkit learner checkpoint (no 'learner' entry); {RETRAIN}"
        )
    if meta["learner"] != learner:
        raise CheckpointError(
            f"checkpoint {path} holds learner '{meta['learner']}', not '{learner}'; load it "
            f"with learner={meta['learner']} {override('checkpoint.load', path)}"
            f"{_plugins_of_run(path.parent)}"
        )
    for key, kind in required.items():
        if not isinstance(meta.get(key), kind):
            found = f"has {key} = {meta[key]!r}" if key in meta else f"lacks '{key}'"
            raise CheckpointError(
                f"checkpoint file {meta_file} {found}, unlike what '{learner}' writes; the file "
                f"is corrupt or from another lfdkit version: {RETRAIN}"
            )
    labels = meta.get("labels", [])
    if not isinstance(labels, list) or not all(x is None or isinstance(x, str) for x in labels):
        raise CheckpointError(
            f"checkpoint file {meta_file} has labels = {labels!r}, not a list of class names; "
            f"{RETRAIN}"
        )
    return meta


def read_arrays(file: Path) -> dict[str, np.ndarray]:
    """Every array of the checkpoint archive ``file`` (``.npz``), or a CheckpointError."""
    incomplete = "the folder is incomplete (copy the whole learner/ folder)"
    arrays = read_npz(file, "checkpoint file", incomplete, RETRAIN)
    for key, value in arrays.items():
        if not np.issubdtype(value.dtype, np.number) or not np.all(np.isfinite(value)):
            raise CheckpointError(
                f"checkpoint file {file} has array '{key}' with non-numeric, NaN or inf values; "
                f"{RETRAIN}"
            )
    return arrays


def check_params(
    learner: str,
    saved: dict[str, Any],
    wanted: dict[str, Any],
    keys: Sequence[str],
    path: Path,
) -> None:
    """Raise CheckpointError if a config (``wanted``) asks for other ``keys`` than a checkpoint
    in ``path`` was trained with (``saved``); keys the config does not give are not checked."""
    changed = [
        f"{key}={saved.get(key)!r} there, {wanted[key]!r} here"
        for key in keys
        if key in wanted and wanted[key] != saved.get(key)
    ]
    if changed:
        raise CheckpointError(
            f"the '{learner}' learner in {path} was trained with other settings: "
            f"{'; '.join(changed)}. Set them to the checkpoint's values (its {META_FILE} lists "
            "them) or train a new model (drop checkpoint.load)"
        )
