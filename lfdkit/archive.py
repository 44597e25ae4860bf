"""Reading ``.npy`` and ``.npz`` files, the sizes they claim checked before their data is read.

A ``.npy`` header states the array's shape and dtype, and numpy allocates that much before it
reads the data: 144 bytes claiming 10^12 rows ask for terabytes. A ``.npz`` member is
compressed: a few MB can inflate to gigabytes. :func:`load_npy` and :func:`load_npz` read the
headers first (and, for ``.npz``, each member's uncompressed size from the archive's
directory), and raise :class:`ArrayTooLarge` when the data would exceed ``max_bytes`` or the
memory available (:func:`lfdkit.budget.available_memory`), or a ``ValueError`` when a header
claims more data than the file holds (it is truncated or corrupt), before a byte of data is
read. Their messages do not name the file (callers do). :func:`read_npz` reads the archives
lfdkit writes itself (checkpoints, preprocessing state) so, with errors that name the file.
"""

from __future__ import annotations

import zipfile
import zlib
from collections.abc import Iterable
from pathlib import Path
from typing import IO

import numpy as np

from lfdkit.budget import gib
from lfdkit.errors import CheckpointError
from lfdkit.reading import open_regular

#: What ``np.load`` raises on a truncated, empty or foreign file.
NUMPY_READ_ERRORS = (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error)


class ArrayTooLarge(ValueError):
    """The arrays of a file would take more memory than may be spent on them."""


def _header(stream: IO[bytes]) -> tuple[tuple[int, ...], np.dtype]:
    """``(shape, dtype)`` of the ``.npy`` data at ``stream``'s position (header read)."""
    from numpy.lib import format as npy

    version = npy.read_magic(stream)
    if version == (1, 0):
        shape, _, dtype = npy.read_array_header_1_0(stream)
    elif version == (2, 0):
        shape, _, dtype = npy.read_array_header_2_0(stream)
    else:
        shape, _, dtype = npy._read_array_header(stream, version)  # type: ignore[attr-defined]
    return tuple(int(n) for n in shape), dtype


def _claimed(shape: tuple[int, ...], dtype: np.dtype) -> int:
    """Bytes of an array of ``shape`` and ``dtype`` (Python integers: no overflow)."""
    n_bytes = int(dtype.itemsize)
    for n in shape:
        n_bytes *= n
    return n_bytes


def _check_header(name: str, stream: IO[bytes], data_bytes: int) -> int:
    """Bytes the ``.npy`` data at ``stream`` claims (``name`` says which); ``ValueError`` when
    the ``data_bytes`` left after its header cannot hold them."""
    start = stream.tell()
    shape, dtype = _header(stream)
    claimed = _claimed(shape, dtype)
    held = data_bytes - (stream.tell() - start)
    if not dtype.hasobject and claimed > held:
        raise ValueError(
            f"{name} claims an array of shape {shape} and type {dtype} ({gib(claimed)}), but "
            f"only {max(held, 0)} bytes of data follow: the file is truncated or corrupt"
        )
    return claimed


def _check_budget(claimed: int, max_bytes: int | None) -> None:
    from lfdkit.budget import available_memory

    limit = available_memory() if max_bytes is None else min(max_bytes, available_memory())
    if claimed > limit:
        what = "the memory available" if max_bytes is None or limit < max_bytes else "the limit"
        raise ArrayTooLarge(
            f"holds arrays of {gib(claimed)} (uncompressed), more than {what} ({gib(limit)})"
        )


def load_npy(path: Path | str, max_bytes: int | None = None) -> np.ndarray:
    """The array of the ``.npy`` file ``path``, its header checked first (see the module
    docstring); no pickles."""
    path = Path(path)
    with open_regular(path, max_bytes) as handle:
        size = handle.seek(0, 2)
        handle.seek(0)
        _check_budget(_check_header("its header", handle, size), max_bytes)
        handle.seek(0)
        return np.load(handle, allow_pickle=False)


def load_npz(
    path: Path | str, keys: Iterable[str] | None = None, max_bytes: int | None = None
) -> dict[str, np.ndarray]:
    """The arrays ``keys`` (``None``: all; absent keys are left out) of the ``.npz`` file
    ``path``, each member's uncompressed size and header checked first; no pickles."""
    path = Path(path)
    with open_regular(path, max_bytes) as handle:
        if not handle.read(4):
            raise EOFError("the file is empty")
        handle.seek(0)
        return _load_members(handle, keys, max_bytes)


def _load_members(
    handle: IO[bytes], keys: Iterable[str] | None, max_bytes: int | None
) -> dict[str, np.ndarray]:
    """:func:`load_npz` of the archive open at ``handle``."""
    with zipfile.ZipFile(handle) as archive:
        members = {
            info.filename.removesuffix(".npy"): info
            for info in archive.infolist()
            if not info.is_dir()
        }
        wanted = list(members) if keys is None else [key for key in keys if key in members]
        for key in wanted:
            with archive.open(members[key]) as member:
                _check_header(f"the header of '{key}'", member, members[key].file_size)
        _check_budget(sum(members[key].file_size for key in wanted), max_bytes)
        handle.seek(0)
        with np.load(handle, allow_pickle=False) as arrays:
            return {key: arrays[key] for key in wanted}


def files_of(path: Path | str) -> list[str]:
    """The names of the arrays in the ``.npz`` file ``path`` (nothing else is read)."""
    with open_regular(path) as handle, zipfile.ZipFile(handle) as archive:
        return [info.filename.removesuffix(".npy") for info in archive.infolist()]


def read_npz(path: Path, what: str, incomplete: str, remedy: str) -> dict[str, np.ndarray]:
    """Every array of ``path``; a :class:`CheckpointError` ``"<what> <path> ...: <remedy>"``
    when it is missing (``incomplete`` says what that means) or cannot be read."""
    if not path.exists():
        raise CheckpointError(f"{what} {path} is missing; {incomplete}: {remedy}")
    try:
        return load_npz(path)
    except ArrayTooLarge as err:
        raise CheckpointError(f"{what} {path} {err}: {remedy}") from err
    except NUMPY_READ_ERRORS as err:
        raise CheckpointError(
            f"{what} {path} cannot be read ({type(err).__name__}: {err}); it is truncated or "
            f"corrupt: {remedy}"
        ) from err
