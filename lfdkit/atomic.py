"""Writing files so that a killed process never leaves a half-written one.

Everything a run writes goes to a temporary name beside its target (``.NAME.PID.tmp.SUFFIX``,
hidden, same folder and so same file system) and is renamed over the target when complete:
``os.replace`` is atomic, so a reader sees the old file or the new one, never a mix.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: Path | str) -> Iterator[Path]:
    """A temporary path to write ``path``'s content to; renamed to ``path`` when the block
    ends without an error (removed when it raises). The suffix is kept, so writers that pick a
    format from it (``savefig``, ``np.savez``) behave as with ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: Path | str, text: str) -> None:
    """``Path(path).write_text(text)``, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
