"""Reading ``.npz`` archives that lfdkit wrote (checkpoints, preprocessing state) with errors
that name the file."""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path

import numpy as np

from lfdkit.errors import CheckpointError

#: What ``np.load`` raises on a truncated, empty or foreign file.
NUMPY_READ_ERRORS = (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error)


def read_npz(path: Path, what: str, incomplete: str, remedy: str) -> dict[str, np.ndarray]:
    """Every array of ``path``; a :class:`CheckpointError` ``"<what> <path> ...: <remedy>"``
    when it is missing (``incomplete`` says what that means) or cannot be read."""
    if not path.is_file():
        raise CheckpointError(f"{what} {path} is missing; {incomplete}: {remedy}")
    try:
        with np.load(path, allow_pickle=False) as archive:
            return {key: archive[key] for key in archive.files}
    except NUMPY_READ_ERRORS as err:
        raise CheckpointError(
            f"{what} {path} cannot be read ({type(err).__name__}: {err}); it is truncated or "
            f"corrupt: {remedy}"
        ) from err
