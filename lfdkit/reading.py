"""Opening the files lfdkit reads: one reader for all of them.

A FIFO where a file should be makes ``open`` wait forever, a device never ends and a folder
fails with a traceback; a hand-edited JSON or YAML file can nest deep enough to exhaust the
interpreter's stack. :func:`open_regular` opens without waiting (``O_NONBLOCK``) and checks that
what it opened is a regular file before a byte is read, and :func:`read_json` and
:func:`read_yaml` turn a file nested too deep into a ``ValueError``. Everything they raise is
an ``OSError`` or a ``ValueError`` that names the file, so a caller's ``except (OSError,
ValueError)`` turns it into its own one-line error (``DataError``, ``CheckpointError``).

Links are followed (a dataset or a run dir may well be a link to the real one); what they
lead to must be a regular file.
"""

from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path
from typing import Any, BinaryIO

from lfdkit.atomic import kind_of

#: The largest JSON or YAML file lfdkit reads (a config, a checkpoint's metadata, a report).
MAX_TEXT_BYTES = 64 << 20


class NotRegularFile(OSError):
    """The file to read is a folder, a FIFO, a socket or a device, or is larger than allowed."""

    def __str__(self) -> str:
        return f"{self.filename} is {self.strerror}"


def size_text(n_bytes: float) -> str:
    """``"1.5 GiB"``, ``"12.3 MiB"``."""
    return f"{n_bytes / 2**30:.3g} GiB" if n_bytes >= 2**30 else f"{n_bytes / 2**20:.3g} MiB"


def _not_regular(path: Path, mode: int) -> NotRegularFile:
    code = errno.EISDIR if stat.S_ISDIR(mode) else errno.EINVAL
    return NotRegularFile(code, f"{kind_of(mode)}, not a regular file", str(path))


def open_regular(path: Path | str, max_bytes: int | None = None) -> BinaryIO:
    """``path`` opened for reading in binary, never waiting on it; :class:`NotRegularFile`
    unless it is (or links to) a regular file of at most ``max_bytes`` bytes."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as err:
        if err.errno == errno.ENXIO:  # a socket: it cannot be opened at all
            raise _not_regular(path, os.stat(path).st_mode) from err
        raise
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise _not_regular(path, info.st_mode)
        if max_bytes is not None and info.st_size > max_bytes:
            raise NotRegularFile(
                errno.EFBIG,
                f"{size_text(info.st_size)}, more than the {size_text(max_bytes)} lfdkit reads "
                "from such a file",
                str(path),
            )
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: Path | str, max_bytes: int | None = None) -> bytes:
    """The content of the regular file ``path`` (see :func:`open_regular`)."""
    with open_regular(path, max_bytes) as handle:
        return handle.read()


def read_text(path: Path | str, max_bytes: int | None = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of the regular file ``path``; ``ValueError`` when it is not UTF-8."""
    data = read_bytes(path, max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"{path} is not UTF-8 text (byte {err.start})") from err


def read_json(path: Path | str) -> Any:
    """The JSON value in ``path``; ``ValueError`` when it is not JSON or nests too deep."""
    text = read_text(path)
    try:
        return json.loads(text)
    except RecursionError as err:
        raise ValueError(f"{path} nests its values too deep to be read") from err


def read_yaml(path: Path | str) -> Any:
    """The YAML value in ``path`` (``yaml.safe_load``: plain data only); ``ValueError`` when
    it is not YAML or nests too deep."""
    import yaml

    text = read_text(path)
    try:
        return yaml.safe_load(text)
    except RecursionError as err:
        raise ValueError(f"{path} nests its values too deep to be read") from err
    except yaml.YAMLError as err:
        detail = " ".join(str(err).split())
        raise ValueError(f"{path} is not valid YAML ({detail})") from err
