"""A multirun's launcher and sweeper settings, checked before its first job.

Hydra's launcher and sweeper plugins take their settings as they come: ``n_jobs=0`` for joblib,
``timeout_min=0`` for submitit, an Optuna interval with NaN, a log scale from 0, reversed bounds,
``n_trials=0`` or a storage in a folder that does not exist all end in a traceback (some after
every job ran), and a Ray cluster address that nobody answers makes ``ray.init`` wait without a
word. :func:`check_multirun` checks each setting a plugin would trip over and raises one
:class:`~lfdkit.errors.ConfigError` naming the key and what it takes;
:class:`~lfdkit.experiments.launchers.FailedJobsCallback` calls it when the multirun starts,
before the sweep dir is claimed.
"""

from __future__ import annotations

import math
import os
import socket
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, TypeGuard

from lfdkit.errors import ConfigError

#: Seconds a Ray cluster's head gets to accept a connection before the multirun is refused.
RAY_CONNECT_TIMEOUT_S = 5.0
#: ``(key, smallest value)`` of submitit's integer settings (``hydra.launcher.<key>``).
SUBMITIT_MINIMA = (
    ("timeout_min", 1),
    ("nodes", 1),
    ("tasks_per_node", 1),
    ("cpus_per_task", 1),
    ("gpus_per_node", 0),
    ("mem_gb", 0),
    ("array_parallelism", 1),
)


def _plain(node: Any) -> dict[str, Any]:
    """A config node as a plain dict, interpolations left as their text (``${...}``)."""
    from omegaconf import DictConfig, OmegaConf

    if isinstance(node, DictConfig):
        plain = OmegaConf.to_container(node, resolve=False)
        return {str(k): v for k, v in plain.items()} if isinstance(plain, dict) else {}
    return dict(node) if isinstance(node, Mapping) else {}


def _given(value: Any) -> bool:
    """Whether ``value`` is set to a value of its own (not null, not an interpolation)."""
    return value is not None and not (isinstance(value, str) and "${" in value)


def _integer(node: dict[str, Any], key: str, minimum: int, what: str) -> None:
    value = node.get(key)
    if not _given(value):
        return
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"hydra.{what}.{key} = {value!r} should be an integer >= {minimum}")


def check_multirun(config: Any) -> None:
    """Raise :class:`ConfigError` naming the key when the multirun ``config``'s launcher or
    sweeper settings would make its plugin fail (see the module docstring)."""
    hydra = config.hydra
    check_launcher(_plain(hydra.launcher))
    sweeper = _plain(hydra.sweeper)
    target = str(sweeper.get("_target_", ""))
    if target.endswith("BasicSweeper"):
        _integer(sweeper, "max_batch_size", 1, "sweeper")
    elif target.endswith("OptunaSweeper"):
        task = [str(o) for o in hydra.overrides.task]
        check_optuna(sweeper, task)


def check_launcher(launcher: dict[str, Any]) -> None:
    """The settings of joblib's, submitit's and Ray's launchers (others are not checked)."""
    target = str(launcher.get("_target_", ""))
    if target.endswith("JoblibLauncher"):
        n_jobs = launcher.get("n_jobs")
        if _given(n_jobs) and (
            isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or not n_jobs
        ):
            raise ConfigError(
                f"hydra.launcher.n_jobs = {n_jobs!r} should be a nonzero integer: the number of "
                "jobs at once, or -1 for one per CPU (-2: all but one)"
            )
        timeout = launcher.get("timeout")
        if _given(timeout) and not (_real(timeout) and timeout > 0):
            raise ConfigError(
                f"hydra.launcher.timeout = {timeout!r} should be null or a finite number of "
                "seconds > 0"
            )
    elif "hydra_submitit_launcher" in target:
        for key, minimum in SUBMITIT_MINIMA:
            _integer(launcher, key, minimum, "launcher")
    elif target.endswith("RayLauncher"):
        init = (launcher.get("ray") or {}).get("init") or {}
        check_ray_address(init.get("address"))


def _real(value: Any) -> TypeGuard[float]:
    """Whether ``value`` is a finite real number (not a boolean)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_ray_address(address: Any) -> None:
    """A Ray cluster address (``HOST:PORT``, ``ray://HOST:PORT``, or ``auto`` with
    ``$RAY_ADDRESS`` set) must accept a connection within :data:`RAY_CONNECT_TIMEOUT_S`:
    ``ray.init`` would otherwise wait for it without a word."""
    if address == "auto":
        address = os.environ.get("RAY_ADDRESS")
    if not _given(address) or address in ("auto", "local"):
        return
    text = str(address)
    host, _, port = text.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        raise ConfigError(
            f"hydra.launcher.ray.init.address = {text!r} should be HOST:PORT (a cluster node's "
            "GCS, e.g. 10.0.0.5:6379), ray://HOST:PORT (Ray Client), auto or null"
        )
    try:
        with socket.create_connection((host.strip("[]"), int(port)), RAY_CONNECT_TIMEOUT_S):
            pass
    except OSError as err:
        why = "no answer" if isinstance(err, TimeoutError) else (err.strerror or str(err))
        raise ConfigError(
            f"hydra.launcher.ray.init.address = {text!r}: no Ray cluster answers there ({why} "
            f"within {RAY_CONNECT_TIMEOUT_S:g} s); start it (ray start --head) or give its "
            "head's address"
        ) from err


def check_optuna(sweeper: dict[str, Any], task: list[str]) -> None:
    """Optuna's trial counts, storage and every search space (``hydra.sweeper.params`` and
    the command line's sweeps)."""
    _integer(sweeper, "n_trials", 1, "sweeper")
    _integer(sweeper, "n_jobs", 1, "sweeper")
    rate = sweeper.get("max_failure_rate")
    if _given(rate) and not (_real(rate) and 0 <= rate <= 1):
        raise ConfigError(f"hydra.sweeper.max_failure_rate = {rate!r} should be in [0, 1]")
    check_storage(sweeper.get("storage"))
    params = sweeper.get("params") or {}
    spaces = [(f"hydra.sweeper.params.{k}", f"{k}={v}") for k, v in params.items()]
    spaces += [(override.split("=", 1)[0], override) for override in task]
    for where, override in spaces:
        check_search_space(where, override)


def check_storage(storage: Any) -> None:
    """An Optuna ``sqlite:///PATH`` storage must be a file lfdkit can create or write (other
    databases are checked by their server)."""
    if not _given(storage):
        return
    text = str(storage)
    if not text.startswith("sqlite:///"):
        return
    path = Path(text.removeprefix("sqlite:///") or ".")
    folder = path.parent
    problem = None
    if not folder.is_dir():
        problem = f"its folder {folder} does not exist"
    elif path.exists() and not path.is_file():
        problem = f"{path} is not a file"
    elif not os.access(path if path.exists() else folder, os.W_OK):
        problem = f"{path if path.exists() else folder} is not writable"
    if problem:
        raise ConfigError(
            f"hydra.sweeper.storage = {text!r} cannot hold the study: {problem}; give a "
            "database in a writable folder (sqlite:///outputs/study.db) or null"
        )


def _sweeps(override: str) -> Iterator[Any]:
    """The value of ``override`` if it is a sweep (``interval``, ``range``, ``a,b``)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    try:
        parsed = OverridesParser.create().parse_override(override)
    except HydraException as err:
        raise ConfigError(f"{override!r}: {' '.join(str(err).split())}") from err
    if parsed.is_sweep_override():
        yield parsed.value()


def check_search_space(where: str, override: str) -> None:
    """An Optuna search space: an interval of two finite numbers, low <= high, low > 0 on a
    log scale; a range with a step that reaches its stop; a choice of at least one value."""
    from hydra.core.override_parser.types import ChoiceSweep, IntervalSweep, RangeSweep

    for space in _sweeps(override):
        if isinstance(space, IntervalSweep):
            low, high, log = space.start, space.end, "log" in space.tags
            if not (_real(low) and _real(high) and low <= high and (low > 0 or not log)):
                scale = " on a log scale, whose low must be > 0" if log else ""
                raise ConfigError(
                    f"{where}: {override.split('=', 1)[1]!r} should be interval(low, high) of "
                    f"two finite numbers with low <= high{scale}; got low={low}, high={high}"
                )
        elif isinstance(space, RangeSweep):
            start, stop, step = space.start, space.stop, space.step
            if not (_real(start) and _real(stop) and _real(step)) or step == 0:
                raise ConfigError(f"{where}: {override.split('=', 1)[1]!r} needs a nonzero step")
            if (stop - start) * step <= 0:
                raise ConfigError(
                    f"{where}: {override.split('=', 1)[1]!r} holds no value (start {start}, "
                    f"stop {stop}, step {step})"
                )
        elif isinstance(space, ChoiceSweep) and not space.list:
            raise ConfigError(f"{where}: {override!r} offers no value")
