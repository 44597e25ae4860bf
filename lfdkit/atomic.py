"""Writing files so that a killed process never leaves a half-written one.

Everything a run writes goes to a temporary name beside its target (``.NAME.PID.tmp.SUFFIX``,
hidden, same folder and so same file system) and is renamed over the target when complete:
``os.replace`` is atomic, so a reader sees the old file or the new one, never a mix.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

#: The names :func:`atomic_path` gives its temporary files, and the staging folders of
#: whole directories (``.learner.tmp``).
TEMPORARY_NAME = re.compile(r"^\..+\.(\d+)\.tmp(\.[^.]*)?$|^\.[^.]+\.tmp$")


def remove_stale(folder: Path | str) -> list[Path]:
    """Delete the temporary files and staging folders under ``folder`` that processes other
    than this one left (killed while writing); return them. Call it only on a folder this
    process holds (:func:`lfdkit.report.claim`), where no one else is writing."""
    removed = []
    for path in sorted(Path(folder).rglob(".*")):
        match = TEMPORARY_NAME.match(path.name)
        if match is None or match.group(1) == str(os.getpid()) or not path.exists():
            continue
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
        removed.append(path)
    return removed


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
