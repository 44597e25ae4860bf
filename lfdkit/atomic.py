"""Writing files so that a killed process never leaves a half-written one, and never writes
through something that is not lfdkit's own file.

Everything a run writes goes to a temporary name beside its target (``.NAME.PID.tmp.SUFFIX``,
hidden, same folder and so same file system) and is renamed over the target when complete:
``os.replace`` is atomic, so a reader sees the old file or the new one, never a mix.

lfdkit never follows a link when it creates or replaces a file of its own: the temporary file
is created exclusively (``O_EXCL | O_NOFOLLOW``), and a target that is a symbolic link, a
folder, a FIFO, a socket or a device is refused (:func:`check_target`), so that nothing
outside the run dir is overwritten. A full disk (or a read-only or forbidden folder) is an
:class:`~lfdkit.errors.OutputError` naming the file, with nothing half-written left behind.
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from lfdkit.errors import OutputError

#: The names :func:`atomic_path` gives its temporary files, and the staging folders of
#: whole directories (``.learner.tmp``).
TEMPORARY_NAME = re.compile(r"^\..+\.(\d+)\.tmp(\.[^.]*)?$|^\.[^.]+\.tmp$")
#: Why a write can fail that the user, not lfdkit, must fix (the disk, the folder's rights).
UNWRITABLE = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO}
)


def kind_of(mode: int) -> str:
    """What a file of ``st_mode`` ``mode`` is, in words (``"a symbolic link"``)."""
    for test, words in (
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a device"),
        (stat.S_ISBLK, "a device"),
    ):
        if test(mode):
            return words
    return "a regular file"


def in_the_way(path: Path, found: str, wanted: str = "file") -> OutputError:
    """The error for ``found`` (``"a symbolic link"``) standing where lfdkit writes ``path``."""
    return OutputError(
        f"{path} is {found}, where lfdkit writes its own {wanted}; lfdkit never writes through "
        "a link or over anything else: remove it, or give the run another directory"
    )


def check_target(path: Path | str, folder: bool = False) -> None:
    """Raise :class:`OutputError` unless ``path`` is absent or is lfdkit's kind of entry: a
    regular file (``folder``: a folder), never a link to one."""
    path = Path(path)
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if not (stat.S_ISDIR(mode) if folder else stat.S_ISREG(mode)):
        raise in_the_way(path, kind_of(mode), "folder" if folder else "file")


def remove_own(path: Path | str) -> None:
    """Remove the file ``path`` lfdkit wrote (an earlier run's report), if there is one;
    :class:`OutputError` when something else stands there (a link, a folder, a FIFO): it is
    not lfdkit's to remove, nor to write over later."""
    check_target(path)
    Path(path).unlink(missing_ok=True)


def own_folder(path: Path | str) -> Path:
    """``path`` created as a folder of lfdkit's own (with its parents); :class:`OutputError`
    when a link or a file stands there."""
    path = Path(path)
    check_target(path, folder=True)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        if err.errno in UNWRITABLE:
            raise unwritable(path, err) from err
        raise
    return path


def unwritable(path: Path, err: OSError) -> OutputError:
    """``err`` (raised writing ``path``, one of :data:`UNWRITABLE`: the user must fix it) as
    one line."""
    return OutputError(
        f"cannot write {path} ({err.strerror or err}); free some space or choose a writable "
        "folder (nothing half-written was left)"
    )


def remove_stale(folder: Path | str) -> list[Path]:
    """Delete the temporary files and staging folders under ``folder`` that processes other
    than this one left (killed while writing); return them. Call it only on a folder this
    process holds (:func:`lfdkit.report.claim`), where no one else is writing."""
    removed = []
    for path in sorted(Path(folder).rglob(".*")):
        match = TEMPORARY_NAME.match(path.name)
        if match is None or match.group(1) == str(os.getpid()) or not path.exists():
            continue
        discard(path)
        removed.append(path)
    return removed


def discard(path: Path) -> None:
    """Delete ``path`` (a folder with its content; a link itself, not what it points to)."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def _create(tmp: Path) -> None:
    """Create ``tmp`` empty, as a new regular file: whatever stood under that name (a file a
    killed process of this pid left, or a planted link) is removed, not written through."""
    discard(tmp)
    try:
        fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_NOFOLLOW, 0o644)
    except OSError as err:
        if err.errno in UNWRITABLE:
            raise unwritable(tmp, err) from err
        raise
    os.close(fd)


@contextmanager
def atomic_path(path: Path | str) -> Iterator[Path]:
    """A temporary path to write ``path``'s content to; renamed to ``path`` when the block
    ends without an error (removed when it raises). The suffix is kept, so writers that pick a
    format from it (``savefig``, ``np.savez``) behave as with ``path``.

    Raises :class:`OutputError` when something other than a regular file stands at ``path``
    (checked before and after the block), or when the disk is full."""
    path = Path(path)
    check_target(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    _create(tmp)
    try:
        yield tmp
        check_target(path)
        os.replace(tmp, path)
    except BaseException as err:
        discard(tmp)
        if isinstance(err, OSError) and err.errno in UNWRITABLE:
            raise unwritable(path, err) from err
        raise


def replace_folder(staging: Path, target: Path) -> None:
    """Put the complete folder ``staging`` in the place of the folder ``target`` (removed
    first); :class:`OutputError` when a link or a file stands at ``target``."""
    check_target(target, folder=True)
    shutil.rmtree(target, ignore_errors=True)
    os.replace(staging, target)


def write_text(path: Path | str, text: str) -> None:
    """``Path(path).write_text(text)``, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
