"""The ``lfdkit`` command.

``lfdkit [OVERRIDES...]`` runs the pipeline through Hydra (``--help``, ``-m`` multirun and
every other Hydra flag work); a few sub-commands do other jobs:

* ``lfdkit plugins [OVERRIDES...]``: every registered name per interface;
* ``lfdkit summary MULTIRUN_DIR``: rebuild an experiment's summary table;
* ``lfdkit record ...``: record demonstrations on the simulated UR5e.
"""

from __future__ import annotations

import importlib
import logging
import sys
from pathlib import Path
from typing import Any

from lfdkit.errors import LfdError

log = logging.getLogger("lfdkit")

#: Sub-command -> "module:function" taking ``argv`` and returning an exit code.
COMMANDS = {
    "plugins": "lfdkit.cli:list_plugins",
    "summary": "lfdkit.experiments.summary:main",
    "record": "lfdkit.robots.record:main",
}


def fail(message: str) -> int:
    print(f"lfdkit: error: {message}", file=sys.stderr)
    return 2


def list_plugins(argv: list[str]) -> int:
    """Print every registered plugin name per interface (after the config's ``plugins:``)."""
    from lfdkit.config import compose, plugin_entries, project_root
    from lfdkit.discovery import load_plugins
    from lfdkit.registry import ALL

    load_plugins(plugin_entries(compose(argv)), search_dirs=[project_root()])
    for kind, registry in ALL.items():
        print(f"{kind + 's':<17}{', '.join(registry.names())}")
    return 0


def _objective(cfg: Any, metrics: dict[str, Any]) -> float | None:
    """The value a sweeper minimises: ``objective: reproduction.dtw`` in the config."""
    from lfdkit.report import flatten

    name = cfg.get("objective")
    if not name:
        return None
    flat = flatten(metrics)
    if name not in flat:
        raise LfdError(f"objective '{name}' is not a metric of this run; metrics: {sorted(flat)}")
    return float(flat[name])


def run_job(cfg: Any) -> float | None:
    """One Hydra job: build the pipeline, run it into the job's output dir, report."""
    from hydra.core.hydra_config import HydraConfig

    from lfdkit.pipeline import Pipeline

    out = Path(HydraConfig.get().runtime.output_dir)
    try:
        result = Pipeline.from_config(cfg, out).run()
        value = _objective(cfg, result.metrics)
    except LfdError as err:
        (out / "error.txt").write_text(f"{type(err).__name__}: {err}\n")
        sys.exit(fail(str(err)))
    reproduction = result.metrics["reproduction"]
    shown = ", ".join(f"{k}={v:.4g}" for k, v in reproduction.items() if k in ("mse", "dtw", "dca"))
    log.info("report in %s (%s; generation %.3f ms)", out, shown, result.metrics["generation_ms"])
    return value


def main(argv: list[str] | None = None) -> int | None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in COMMANDS:
        module, _, function = COMMANDS[argv[0]].partition(":")
        try:
            handler = getattr(importlib.import_module(module), function)
            return handler(argv[1:])
        except LfdError as err:
            return fail(str(err))
    import hydra

    from lfdkit.config import config_dir

    try:
        folder = config_dir()
    except LfdError as err:
        return fail(str(err))
    sys.argv = [sys.argv[0], *argv]
    hydra.main(config_path=str(folder), config_name="config", version_base="1.3")(run_job)()
    return 0


if __name__ == "__main__":
    sys.exit(main())
