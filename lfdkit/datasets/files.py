"""A folder of the user's own demonstrations.

Formats (one demonstration per file; files sorted by name):

* ``.csv``: UTF-8 text, comma-separated. The first line is a header naming the columns, then
  one row per sample (blank lines are ignored). Columns ``x``, ``y`` and optionally ``z`` are
  positions; an optional ``t`` (or ``time``) column gives seconds, strictly increasing. Without
  ``t`` the samples are spaced ``1 / rate_hz`` apart. Other columns are allowed if numeric.
* ``.npy``: an ``(n_points, n_dims)`` array of positions, spaced ``1 / rate_hz`` apart.
* ``.npz``: arrays ``positions`` ``(n_points, n_dims)``, optional ``times`` ``(n_points,)``
  and an optional string ``label``.
* ``.hdf5`` / ``.h5``: a robomimic-layout dataset (``lfdkit record --task ...`` writes one),
  read by :func:`lfdkit.manipulation.robomimic_io.read_demonstrations`: one demonstration per
  ``data/demo_<i>``, whose positions are ``obs/robot0_eef_pos`` ``(T, 3)`` in metres (give
  ``units=m``) at the file's control rate; this one file holds many demonstrations. Needs
  h5py (``lfdkit[sim]``).
* ``.bag`` (ROS 1) and ROS 2 bag folders (``metadata.yaml`` with ``.db3`` or ``.mcap``): one
  demonstration per bag, the ``topic``'s PoseStamped positions or TF translations (of the child
  frame ``frame``) in metres, or JointState positions in radians
  (:mod:`lfdkit.datasets.rosbag_io`; needs rosbags, ``lfdkit[robotdata]``).
* LeRobot dataset folders (``meta/info.json``, ``data/chunk-*/episode_*.parquet``): one
  demonstration per episode, its ``observation.state`` (or the ``columns`` of it) over
  ``timestamp`` (:mod:`lfdkit.datasets.lerobot_io`; needs pyarrow, ``lfdkit[robotdata]``).

``path`` may also be one ROS 2 bag or LeRobot dataset folder itself.

Files and folders whose names start with ``.`` are ignored (editor backups, macOS ``._``
files, ``.ipynb_checkpoints``). Every demonstration needs at least 2 samples, finite values and
the same number of coordinates as the others.

The label is the ``.npz`` ``label`` (or the ``.hdf5`` file's task) if present, else the name of the sub-folder the file is in,
else the file name up to its last ``_`` (``A_03.csv`` -> ``A``), else the ``label`` option.

A file that cannot be used raises :class:`~lfdkit.errors.DataError` naming the file (and the
line and column for CSV problems). With ``on_error="skip"`` such files are left out instead,
with one logged warning each, and :meth:`FilesDataset.report` says how many and why; if no file
is left, the error is raised anyway.
"""

from __future__ import annotations

import csv
import errno
import io
import logging
import os
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from lfdkit.archive import NUMPY_READ_ERRORS, ArrayTooLarge, files_of, load_npy, load_npz
from lfdkit.datasets.base import Dataset
from lfdkit.datasets.lerobot_io import is_lerobot, read_lerobot
from lfdkit.datasets.rosbag_io import is_ros2_bag, read_bag
from lfdkit.errors import ConfigError, DataError
from lfdkit.reading import NotRegularFile, read_bytes
from lfdkit.registry import DATASETS
from lfdkit.schema import Config, param
from lfdkit.types import Demonstration, DemoSet, magnitude_problem

log = logging.getLogger(__name__)

SUFFIXES = (".csv", ".npy", ".npz", ".hdf5", ".h5", ".bag")
HDF5_SUFFIXES = (".hdf5", ".h5")
#: What a folder of the kind reads as (a folder of no kind is searched).
FOLDER_KINDS: dict[str, Callable[[Path], bool]] = {"rosbag2": is_ros2_bag, "lerobot": is_lerobot}
TIME_COLUMNS = ("t", "time", "times")
POSITION_COLUMNS = ("x", "y", "z")
HEADER_HINT = "a header row such as 'x,y' or 't,x,y,z'"
#: Larger files are refused before they are read (a demonstration is a few MB at most).
MAX_FILE_BYTES = 1 << 30


def _fail(path: Path, reason: str) -> DataError:
    """``"<path> <reason>"``, or ``"<path>, <reason>"`` for a reason starting ``line``."""
    return DataError(f"{path}{', ' if reason.startswith('line') else ' '}{reason}")


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _unopenable(path: Path, err: OSError) -> DataError:
    """Why ``path`` could not be opened (:func:`lfdkit.reading.open_regular`), in one line."""
    if isinstance(err, NotRegularFile) and err.errno == errno.EFBIG:
        return _fail(path, f"is {err.strerror}; downsample it")
    if isinstance(err, NotRegularFile):
        return _fail(path, f"is {err.strerror}; put the recording itself there")
    return _fail(
        path, f"cannot be opened ({err.strerror or err}); check that it exists and is readable"
    )


def _read_text(path: Path) -> str:
    try:
        data = read_bytes(path, MAX_FILE_BYTES)
    except OSError as err:
        raise _unopenable(path, err) from err
    if b"\x00" in data:
        raise _fail(path, "holds NUL bytes: it is a binary file, not CSV text; re-export it as CSV")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise _fail(
            path,
            f"is not UTF-8 text (byte 0x{data[err.start]:02x} on line {line}); "
            "save it as UTF-8 CSV",
        ) from err


def _csv_rows(path: Path, text: str) -> list[tuple[int, list[str]]]:
    """``(line number, cells)`` of every record, blank lines included (cells ``[]``)."""
    reader = csv.reader(io.StringIO(text, newline=""))
    rows = []
    try:
        for cells in reader:
            rows.append((reader.line_num, [c.strip() for c in cells]))
    except csv.Error as err:
        raise _fail(path, f"is not valid CSV near line {reader.line_num} ({err})") from err
    return [(line, cells if any(cells) else []) for line, cells in rows]


def _names(cells: Sequence[str]) -> list[str]:
    return [cell.lower() for cell in cells]


def _is_header(cells: Sequence[str]) -> bool:
    return {"x", "y"} <= set(_names(cells))


def _header_problem(rows: list[tuple[int, list[str]]]) -> str | None:
    """Why the first line is not a header (``None``: it is one)."""
    first = rows[0][1]
    later = next((n for n, cells in rows[1:] if _is_header(cells)), None)
    where = f" (a header is on line {later})" if later else ""
    hint = ""
    if not first:
        what = "line 1 is blank"
    elif first[0].startswith("#"):
        what = f"line 1 is a comment ({','.join(first)!r})"
        hint = "; delete comment lines or the '#' (numpy.savetxt: pass comments='')"
    elif all(_is_number(cell) for cell in first):
        what = f"line 1 holds numbers ({','.join(first)}), not a header"
    elif not _is_header(first):
        separator = next((s for s in (";", "\t", "|") if s in first[0]), None)
        if len(first) == 1 and separator:
            return (
                f"line 1 ({first[0]!r}) uses {separator!r} as separator; "
                "columns must be separated by commas"
            )
        what = f"line 1 ({','.join(first)!r}) does not name the columns x and y"
    else:
        return None
    return f"{what}{where}; {HEADER_HINT} must be the first line{hint}"


def _columns(path: Path, header: list[str]) -> tuple[list[int], int | None]:
    """Indices of the position columns and of the time column (``None``: no time column)."""
    names = _names(header)
    if "" in names:
        raise _fail(
            path,
            f"line 1: column {names.index('') + 1} of the header has no name; name it or "
            "remove the extra separator",
        )
    duplicated = sorted(name for name, count in Counter(names).items() if count > 1)
    if duplicated:
        raise _fail(path, f"line 1 names the column(s) {duplicated} twice; keep one of each")
    positions = [name for name in POSITION_COLUMNS if name in names]  # x, y checked already
    times = [name for name in TIME_COLUMNS if name in names]
    if len(times) > 1:
        raise _fail(path, f"line 1 names several time columns {times}; keep one")
    return [names.index(c) for c in positions], names.index(times[0]) if times else None


def _parse_row(path: Path, line: int, cells: list[str], header: list[str]) -> list[float]:
    if _names(cells) == _names(header):
        raise _fail(
            path,
            f"line {line} repeats the header; only the first row may be a header "
            "(were two recordings joined? put each in its own file)",
        )
    if cells[0].startswith("#"):
        raise _fail(path, f"line {line} is a comment; comments are not allowed, delete the line")
    if len(cells) != len(header):
        raise _fail(
            path,
            f"line {line} has {len(cells)} value(s) for the {len(header)} columns of the header "
            f"({','.join(header)}); every row needs one value per column",
        )
    values = []
    for column, (name, cell) in enumerate(zip(header, cells, strict=True), start=1):
        try:
            values.append(float(cell))
        except ValueError as err:
            what = "is empty" if not cell else f"is {cell!r}, not a number"
            raise _fail(
                path,
                f"line {line}, column {name!r} ({column}) {what}; only the first row may be "
                "a header, every other row holds numbers",
            ) from err
    return values


def _read_csv(path: Path, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    rows = _csv_rows(path, _read_text(path))
    if not any(cells for _, cells in rows):
        raise _fail(path, f"is empty; write {HEADER_HINT} and at least 2 samples, or delete it")
    problem = _header_problem(rows)
    if problem:
        raise _fail(path, problem)
    header = rows[0][1]
    position_columns, time_column = _columns(path, header)
    samples = [(line, cells) for line, cells in rows[1:] if cells]
    if not samples:
        raise _fail(path, "has a header but no samples; a demonstration needs at least 2")
    lines = [line for line, _ in samples]
    values = np.array([_parse_row(path, line, cells, header) for line, cells in samples])
    positions = values[:, position_columns]
    times = np.arange(len(values)) / rate_hz if time_column is None else values[:, time_column]
    _check_samples(
        path,
        positions,
        times,
        where=lambda i: f"line {lines[i]}",
        columns=[header[i] for i in position_columns],
    )
    return positions, times


def _check_samples(
    path: Path,
    positions: np.ndarray,
    times: np.ndarray,
    where: Callable[[int], str],
    columns: Sequence[str] | None = None,
) -> None:
    """Raise :class:`DataError` naming ``path`` unless the arrays make a demonstration.

    ``where(i)`` says where sample ``i`` is in the file (``"line 4"``, ``"row 3"``);
    ``columns`` names the position columns (default: their indices).
    """
    for name, array in (("positions", positions), ("times", times)):
        if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
            raise _fail(path, f"has {name} of type {array.dtype}, not real numbers")
    if positions.ndim != 2 or positions.shape[1] < 1:
        raise _fail(
            path,
            f"has positions of shape {positions.shape}; expected (n_points, n_dims), e.g. "
            "(1000, 2)",
        )
    if positions.shape[0] < 2:
        raise _fail(path, f"has {positions.shape[0]} sample(s); a demonstration needs at least 2")
    _check_magnitude(path, positions, "positions")
    _check_magnitude(path, times, "times")
    bad = ~np.isfinite(positions)
    if bad.any():
        point, column = (int(k) for k in np.argwhere(bad)[0])
        name = repr(columns[column]) if columns else str(column)
        raise _fail(
            path,
            f"has NaN or inf in sample {point + 1} of {len(positions)} ({where(point)}, "
            f"column {name}); remove or interpolate missing samples",
        )
    if times.shape != (positions.shape[0],):
        raise _fail(
            path,
            f"has times of shape {times.shape} for {positions.shape[0]} samples; "
            "give one time stamp per sample",
        )
    if not np.all(np.isfinite(times)):
        point = int(np.argmax(~np.isfinite(times)))
        raise _fail(
            path,
            f"has a NaN or inf time stamp in sample {point + 1} of {len(times)} ({where(point)})",
        )
    steps = np.diff(times)
    if np.any(steps <= 0):
        point = int(np.argmax(steps <= 0)) + 1
        raise _fail(
            path,
            f"has time {times[point]:g} at {where(point)}, not after {times[point - 1]:g} at "
            f"{where(point - 1)}; time stamps must increase strictly (sort the samples or drop "
            "duplicates)",
        )


def _check_magnitude(path: Path, values: np.ndarray, name: str) -> None:
    problem = magnitude_problem(values, name)
    if problem:
        raise _fail(path, problem)


def _numpy_error(path: Path, err: Exception) -> DataError:
    return _fail(
        path,
        f"cannot be read as a NumPy file ({type(err).__name__}: {err}); it is truncated, "
        f"corrupt or not written by numpy.{'save' if path.suffix.lower() == '.npy' else 'savez'}: "
        "re-export it",
    )


@contextmanager
def _numpy_errors(path: Path) -> Iterator[None]:
    """Inside the block, what reading the NumPy file ``path`` raises becomes one DataError."""
    try:
        yield
    except NotRegularFile as err:
        raise _unopenable(path, err) from err
    except ArrayTooLarge as err:
        raise _fail(path, f"{err}; downsample it") from err
    except OSError as err:
        raise _unopenable(path, err) from err
    except NUMPY_READ_ERRORS as err:
        raise _numpy_error(path, err) from err


def _read_npy(path: Path, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    with _numpy_errors(path):
        positions = load_npy(path, MAX_FILE_BYTES)
    times = np.arange(len(positions) if positions.ndim else 0) / rate_hz
    _check_samples(path, positions, times, where=lambda i: f"row {i}")
    return positions, times


def _read_npz(path: Path, rate_hz: float) -> tuple[np.ndarray, np.ndarray, str | None]:
    with _numpy_errors(path):
        arrays = load_npz(path, ("positions", "times", "label"), MAX_FILE_BYTES)
        if "positions" not in arrays:
            raise _fail(
                path,
                f"has no array named 'positions' (it holds {files_of(path)}); save it with "
                "numpy.savez(file, positions=..., times=...)",
            )
    positions = arrays["positions"]
    default_times = np.arange(len(positions) if positions.ndim else 0) / rate_hz
    times = arrays.get("times", default_times)
    _check_samples(path, positions, times, where=lambda i: f"row {i}")
    label = arrays.get("label")
    if label is None:
        return positions, times, None
    if label.size != 1 or label.dtype.kind not in "USiu":
        raise _fail(
            path,
            f"has a 'label' array of shape {label.shape} and type {label.dtype}; store one string",
        )
    value = label.reshape(()).item()
    if isinstance(value, bytes):
        try:
            value = value.decode("utf-8")
        except UnicodeDecodeError as err:
            raise _fail(path, "has a 'label' of bytes that are not UTF-8; store a str") from err
    return positions, times, str(value)


def _folder_kind(folder: Path) -> str | None:
    """``"rosbag2"`` or ``"lerobot"`` if ``folder`` is read as one recording, else ``None``."""
    return next((kind for kind, test in FOLDER_KINDS.items() if test(folder)), None)


def _label_from_name(path: Path, root: Path) -> str | None:
    if path == root:
        return None
    if path.parent != root:
        return path.parent.name
    stem, sep, _ = path.stem.rpartition("_")
    return stem if sep else None


def _walk(
    folder: Path,
    files: list[Path],
    hidden: list[Path],
    problems: list[tuple[Path, str]],
    searched: dict[Path, Path],
    lineage: frozenset[Path],
) -> None:
    """Collect every file under ``folder`` into ``files`` (demonstration files whose names
    start with ``.`` into ``hidden``; hidden folders are not searched), following links to
    folders. Each folder is searched once: ``searched`` maps the real path of every folder
    searched (or to be searched as itself, not through a link) to where; a sub-folder that
    cannot be listed, that links back to one of ``lineage`` (the real folders above it) or to
    a folder searched elsewhere goes to ``problems`` with the reason. A ROS 2 bag or LeRobot
    dataset folder goes to ``files``, unsearched."""
    try:
        entries = sorted(os.scandir(folder), key=lambda entry: entry.name)
    except OSError as err:
        problems.append((folder, f"cannot be read ({err.strerror or err}); check its permissions"))
        return
    for entry in entries:
        path = Path(entry.path)
        try:
            is_folder = entry.is_dir()  # follows links
        except OSError:
            is_folder = False
        if entry.name.startswith("."):
            if path.suffix.lower() in SUFFIXES:
                hidden.append(path)
            continue
        if not is_folder or _folder_kind(path):
            files.append(path)
            continue
        real = path.resolve()
        if real in lineage:
            problems.append((path, f"links back to {real}, a folder already searched"))
        elif entry.is_symlink() and real in searched:
            problems.append(
                (path, f"links to {real}, a folder already searched (as {searched[real]})")
            )
        else:
            searched.setdefault(real, path)
            _walk(path, files, hidden, problems, searched, lineage | {real})


def _real_folders(root: Path) -> dict[Path, Path]:
    """``{real path: path}`` of ``root`` and every folder under it that is no link (they are
    searched as themselves: a link to one is a duplicate)."""
    found = {root.resolve(): root}
    for top, folders, _ in os.walk(root):
        folders[:] = [name for name in folders if not name.startswith(".")]
        for name in folders:
            path = Path(top) / name
            if not path.is_symlink():
                found.setdefault(path.resolve(), path)
    return found


def _same_files(files: list[Path]) -> list[tuple[Path, str]]:
    """``(path, reason)`` of each of ``files`` that is the same file (device and inode) as one
    before it, files reached through no link first: read twice, its demonstration would count
    twice."""
    first: dict[tuple[int, int], Path] = {}
    duplicates = []
    for path in sorted(files, key=lambda p: (p.is_symlink(), p)):
        try:
            info = path.stat()
        except OSError:
            continue  # reading it says why
        key = (info.st_dev, info.st_ino)
        if key in first:
            duplicates.append((path, f"is the same file as {first[key]}, already read"))
        else:
            first[key] = path
    return duplicates


@dataclass(frozen=True)
class FilesConfig(Config):
    path: str = param(
        doc="the folder of demonstration files (searched recursively), or one ROS 2 bag or "
        "LeRobot dataset folder"
    )
    units: str = param(
        "unit",
        "unit of the positions, carried into the report (ROS bags: left as 'unit', m for "
        "poses and TF, rad for joints)",
    )
    rate_hz: float = param(100.0, "sample rate of files without time stamps", gt=0)
    label: str | None = param(None, "label of files that give none")
    topic: str | None = param(
        None, "the ROS bags' topic to read (null: the bag's one PoseStamped topic)"
    )
    frame: str | None = param(None, "the TF child frame to follow, for a tf2_msgs topic")
    columns: list[int] | None = param(
        None, "indices of LeRobot's observation.state to keep (null: all)", ge=0, each=True
    )
    on_error: Literal["raise", "skip"] = param(
        "raise",
        "raise: a file that cannot be used stops the load naming it; skip: such files (and "
        "files whose number of coordinates differs from most files') are left out with a "
        "warning each and counted in the report",
    )

    def check(self) -> None:
        if not self.path:
            raise ConfigError("dataset 'files' needs dataset.path=FOLDER")


def common_channels(demos: list[Demonstration]) -> tuple[list[Demonstration], list[str]]:
    """``demos`` with only the channels (orientations, gripper, joints) that every one of them
    carries, and the names of those dropped (logged): files of several formats (a bag's poses
    and a table's positions) are learnt together on what they share."""
    if not demos:
        return demos, []
    shared = set.intersection(*(set(d.channels) for d in demos))
    if len({d.joints.shape[1] for d in demos if d.joints is not None}) > 1:
        shared.discard("joints")
    dropped = sorted(set().union(*(set(d.channels) for d in demos)) - shared)
    if not dropped:
        return demos, []
    log.warning(
        "dataset 'files': not every file carries %s; learnt from the positions%s only",
        ", ".join(dropped),
        "".join(f", {name}" for name in sorted(shared)),
    )
    cleared: dict[str, Any] = {name: None for name in dropped}
    if "joints" in dropped:
        cleared["joint_names"] = None
    return [d.replace(**cleared) if set(d.channels) & set(dropped) else d for d in demos], dropped


@DATASETS.register("files", FilesConfig)
class FilesDataset(Dataset):
    """Demonstrations read from ``path`` (see the module docstring for the formats); parameters:
    :class:`FilesConfig`."""

    config: FilesConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self.folder = Path(self.config.path).expanduser()
        self._report: dict[str, Any] = {}

    def _files(self) -> tuple[list[Path], list[tuple[Path, str]]]:
        """The demonstration files under :attr:`path`, sorted, and the sub-folders that could
        not be searched and the files found twice (``(path, reason)``); raises if there are no
        files."""
        root = self.folder
        if not root.exists():
            raise DataError(f"dataset 'files': folder {root} does not exist; check dataset.path")
        if not root.is_dir():
            raise DataError(
                f"dataset 'files': {root} is a file; dataset.path must be the folder holding "
                "the demonstration files"
            )
        if _folder_kind(root):
            return [root], []
        everything: list[Path] = []
        hidden: list[Path] = []
        folders: list[tuple[Path, str]] = []
        _walk(root, everything, hidden, folders, _real_folders(root), frozenset({root.resolve()}))
        everything.sort()
        files = [p for p in everything if p.suffix.lower() in SUFFIXES or p.is_dir()]
        duplicates = _same_files(files)
        folders += duplicates
        files = [p for p in files if p not in {path for path, _ in duplicates}]
        if not files and not folders:
            others = [str(p.relative_to(root)) for p in everything][:5]
            found = f"; it holds {len(everything)} other file(s), e.g. {others}" if others else ""
            ignored = (
                f"; {len(hidden)} file(s) under names starting with '.' are ignored"
                if hidden
                else ""
            )
            raise DataError(
                f"dataset 'files': no .csv, .npy or .npz files in {root} (nor .hdf5, ROS "
                f"bags or LeRobot datasets; searched recursively){found}{ignored}; see the "
                "README, 'Your own demonstrations'"
            )
        return files, sorted(folders)

    def load(self) -> DemoSet:
        root = self.folder
        files, folders = self._files()
        demos: list[Demonstration] = []
        skipped: list[dict[str, str]] = []
        for folder, reason in folders:
            what = "sub-folder" if folder.is_dir() else "file"
            error = f"dataset 'files': {what} {folder} {reason}"
            if self.config.on_error == "raise":
                raise DataError(f"{error}; fix it, or set dataset.on_error=skip to leave it out")
            skipped.append(self._skip(folder, error))
        for path in files:
            try:
                demos.extend(self._read(path, root))
            except DataError as err:
                if self.config.on_error == "raise":
                    raise
                skipped.append(self._skip(path, str(err)))
        demos = self._same_dims(demos, skipped)
        demos, dropped = common_channels(demos)
        skipped.sort(key=lambda entry: entry["file"])
        if not demos:
            raise DataError(
                f"dataset 'files': none of the {len(files)} files in {root} could be used "
                f"(on_error=skip); first error: {skipped[0]['reason']}"
                if skipped
                else f"dataset 'files': no demonstration in {root}"
            )
        self._report = {
            "files": len(demos),
            "skipped": len(skipped),
            "skipped_files": skipped,
            **({"dropped_channels": dropped} if dropped else {}),
        }
        return DemoSet(tuple(demos), root.name, {"dataset": "files", "path": str(root)})

    def report(self) -> dict[str, Any]:
        """After :meth:`load`: ``files`` loaded, ``skipped`` count and ``skipped_files``
        (``[{"file": path relative to the folder, "reason": the error}]``), and
        ``dropped_channels`` where some files carried channels that others lack."""
        return dict(self._report)

    def _skip(self, path: Path, reason: str) -> dict[str, str]:
        log.warning("dataset 'files': skipped %s: %s", path, reason)
        return {"file": str(path.relative_to(self.folder)), "reason": reason}

    def _same_dims(
        self, demos: list[Demonstration], skipped: list[dict[str, str]]
    ) -> list[Demonstration]:
        """``demos`` if they share one dimensionality; else raise, or (skip) keep the most
        common one (ties: the first file's) and skip the others."""
        counts = Counter(d.n_dims for d in demos)  # in order of first appearance
        if len(counts) < 2:
            return demos
        kept = max(counts, key=counts.__getitem__)
        first = next(d for d in demos if d.n_dims == kept)
        odd = [d for d in demos if d.n_dims != kept]
        if self.config.on_error == "raise":
            raise DataError(
                f"dataset 'files' mixes dimensions: {odd[0].source} has {odd[0].n_dims} "
                f"coordinates but {first.source} has {kept} ({counts[kept]} of {len(demos)} "
                f"files have {kept}); every file needs the same position columns"
            )
        for demo in odd:
            skipped.append(
                self._skip(
                    Path(demo.source),
                    f"{demo.source} has {demo.n_dims} coordinates, {counts[kept]} other files "
                    f"have {kept}",
                )
            )
        return [d for d in demos if d.n_dims == kept]

    def _read(self, path: Path, root: Path) -> list[Demonstration]:
        label = _label_from_name(path, root) or self.config.label
        suffix = path.suffix.lower()
        kind = _folder_kind(path) if path.is_dir() else None
        if kind == "lerobot":
            return [
                self._demo(Path(episode.source), episode.positions, episode.times, label, "frame")
                for episode in read_lerobot(path, self.config.columns)
            ]
        if kind == "rosbag2" or suffix == ".bag":
            positions, times, unit, quats = read_bag(path, self.config.topic, self.config.frame)
            units = unit if self.config.units == "unit" else self.config.units
            return [self._demo(path, positions, times, label, "message", units, quats)]
        if suffix in HDF5_SUFFIXES:
            from lfdkit.manipulation.robomimic_io import read_demonstrations

            return read_demonstrations(path, self.config.units)
        if suffix == ".csv":
            positions, times = _read_csv(path, self.config.rate_hz)
        elif suffix == ".npy":
            positions, times = _read_npy(path, self.config.rate_hz)
        else:
            positions, times, stored = _read_npz(path, self.config.rate_hz)
            label = stored if stored is not None else label
        return [Demonstration(positions, times, label, self.config.units, source=str(path))]

    def _demo(
        self,
        path: Path,
        positions: np.ndarray,
        times: np.ndarray,
        label: str | None,
        sample: str,
        units: str | None = None,
        orientations: np.ndarray | None = None,
    ) -> Demonstration:
        """The demonstration of arrays read from ``path`` (:func:`_check_samples`; ``sample``
        names a sample in its errors: ``"frame"`` gives ``frame 0``, ...), with its
        ``orientations`` (xyzw) if the file has them."""
        _check_samples(path, positions, times, where=lambda i: f"{sample} {i}")
        units = units or self.config.units
        return Demonstration(positions, times, label, units, str(path), orientations=orientations)
