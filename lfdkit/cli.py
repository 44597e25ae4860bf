"""The ``lfdkit`` command.

``lfdkit [OVERRIDES...]`` runs the pipeline through Hydra (``--help``, ``-m`` multirun and
every other Hydra flag work); a few sub-commands do other jobs:

* ``lfdkit plugins [OVERRIDES...]``: every registered name per interface;
* ``lfdkit summary MULTIRUN_DIR``: rebuild an experiment's summary table;
* ``lfdkit record KEY=VALUE...``: record demonstrations on the simulated UR5e (handwriting, or
  with ``task=lift|stack|door`` robosuite manipulation to an HDF5 file; the recorder's flags
  work too, :mod:`lfdkit.record_overrides`);
* ``lfdkit show RUN_DIR``: a finished (or stopped) run's config, metrics, files and figures;
* ``lfdkit eval RUN_DIR [OVERRIDES...]``: a run's learner scored on other data
  (``dataset=...``, ``split.n_test=...``, ``label=...``, ``metrics=[...]``);
* ``lfdkit --version``: lfdkit's version.
"""

from __future__ import annotations

import importlib
import logging
import os
import shlex
import sys
from pathlib import Path
from typing import Any

from lfdkit.config import register_resolvers
from lfdkit.console import escape_logs, fail
from lfdkit.errors import ConfigError, LfdError, one_line
from lfdkit.rundir import ERROR_FILE, TRAINING_CHECKPOINT

log = logging.getLogger("lfdkit")

# Jobs on remote workers (Ray, submitit) import this module before their config is resolved.
register_resolvers()


#: The output dir of the job running now (for the message of a signal that ends it).
_RUN_DIR: Path | None = None
#: How to resume the job running now, if it is a multirun job: in place (its sweep folder).
_IN_PLACE = False

#: Sub-command -> "module:function" taking ``argv`` and returning an exit code.
COMMANDS = {
    "plugins": "lfdkit.cli:list_plugins",
    "summary": "lfdkit.experiments.summary:main",
    "record": "lfdkit.record_overrides:main",
    "export": "lfdkit.export:main",
    "show": "lfdkit.run_commands:show",
    "eval": "lfdkit.run_commands:eval_main",
}


def list_plugins(argv: list[str]) -> int:
    """Print every registered plugin name per interface, or, for each plugin named in
    ``argv`` (``lfdkit plugins gan``), its parameters: type, default and meaning.

    Lists the built-ins, installed entry points, the plugins shipped in the project's
    ``plugins/`` folder, and what the config (with ``argv``'s overrides) lists under
    ``plugins:``; nothing else is imported (no file of the working directory's).
    """
    from lfdkit.config import compose_checked, plugin_entries, project_root
    from lfdkit.discovery import SHIPPED_PREFIX, load_plugins
    from lfdkit.names import did_you_mean
    from lfdkit.registry import ALL, config_of
    from lfdkit.schema import describe

    if any(arg in ("-h", "--help") for arg in argv):
        print(
            "usage: lfdkit plugins [NAME...] [OVERRIDES...]  (e.g. lfdkit plugins gan, "
            "lfdkit plugins preprocess=smooth)"
        )
        return 0
    names = [arg for arg in argv if "=" not in arg]
    overrides = [arg for arg in argv if "=" in arg]
    shipped = [
        f"{SHIPPED_PREFIX}plugins/{p.name}" for p in sorted(project_root().glob("plugins/*.py"))
    ]
    load_plugins([*shipped, *plugin_entries(compose_checked(overrides))])
    if not names:
        for kind, registry in ALL.items():
            print(f"{kind + 's':<17}{', '.join(registry.names())}")
        return 0
    every = sorted({n for registry in ALL.values() for n in registry.names()})
    for name in names:
        found = [(kind, registry) for kind, registry in ALL.items() if name in registry]
        if not found:
            return fail(f"no plugin is named '{name}'.{did_you_mean(name, every)}")
        for kind, registry in found:
            cls = registry.get(name)
            doc = " ".join((cls.__doc__ or "").split("\n\n")[0].split())
            doc = doc.split(" (parameters")[0].split("; parameters")[0].rstrip(".") + "."
            print(f"{kind} '{name}' ({cls.__module__}.{cls.__qualname__}): {doc}")
            rows = describe(config_of(cls))
            if not rows:
                print("  (no parameters)")
            for key, type_, default, text in rows:
                print(f"  {key:<22} {type_:<24} {default:<16} {text}")
    return 0


def _resume_hint(out: Path) -> str:
    """``resume with: lfdkit ...`` for the job in ``out``: the job's own overrides plus
    ``checkpoint.resume``; a multirun job is resumed in place, so that its sweep folder ends
    complete. Each word is quoted for the shell, and the run dir for Hydra's grammar too
    (:func:`lfdkit.config.override`: a comma or a space in it would break the pasted command)."""
    from hydra.core.hydra_config import HydraConfig

    from lfdkit.config import override

    overrides = [
        o
        for o in HydraConfig.get().overrides.task
        if not o.startswith(("checkpoint.resume=", "hydra.run.dir="))
    ]
    words = ["lfdkit", *overrides, override("checkpoint.resume", out)]
    if _IN_PLACE:
        words.append(override("hydra.run.dir", out))
    return "resume with: " + shlex.join(words)


def _farewell(signal_name: str) -> str:
    """What a signal that ends the process says: whether the run dir holds a finished report
    and, if a training checkpoint was kept, how to resume."""
    from lfdkit import report

    out = _RUN_DIR
    report.release_all()
    if out is None:
        return f"lfdkit: interrupted by {signal_name} before a run started"
    state = report.status(out)
    if state == report.COMPLETE:
        return f"lfdkit: interrupted by {signal_name}; the report in {out} had been finished"
    message = f"lfdkit: interrupted by {signal_name}; {out} holds no finished report"
    if (out / TRAINING_CHECKPOINT).is_file():
        message += f"; its training checkpoint was kept, {_resume_hint(out)}"
    return message


def _write_error(out: Path, err: BaseException) -> None:
    """Leave ``err`` as one line in ``out/error.txt``; a disk too full to take it does not
    hide ``err`` itself."""
    from lfdkit.atomic import write_text

    if out.is_symlink():  # lfdkit never writes through a link (the run said so)
        return
    try:
        write_text(out / ERROR_FILE, f"{type(err).__name__}: {' '.join(str(err).split())}\n")
    except (LfdError, OSError) as failed:
        log.warning("could not write %s: %s", out / ERROR_FILE, failed)


def run_job(cfg: Any) -> float | None:
    """One Hydra job: build the pipeline, run it into the job's output dir, report.

    Returns the ``objective`` metric (None without one) for a sweeper to minimise. A job that
    raises :class:`LfdError` leaves ``error.txt`` in its output dir; a single run then exits
    with code 2, while a multirun job logs the error and returns None (no value) so that the
    other jobs go on under any launcher. Any other exception (a bug) keeps its traceback in a
    single run; in a multirun it is logged with its traceback and left in ``error.txt``, and
    the job fails like one that raised :class:`LfdError`: one job's crash never takes the
    sweep's summary with it. Optuna records a trial without a value as failed and goes on (a
    NaN would make its sweeper raise), and ``lfdkit.experiments.launchers.FailedJobsCallback``
    ends the multirun with code 2 naming the failed jobs.
    """
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from lfdkit.atomic import remove_own
    from lfdkit.config import to_plain
    from lfdkit.experiments.launchers import stamp_job
    from lfdkit.interrupt import RunInterrupted
    from lfdkit.pipeline import Pipeline
    from lfdkit.report import DirectoryInUse, claim, figure_mode

    escape_logs()
    shown = cfg.get("print_config", False)
    if not isinstance(shown, bool):
        sys.exit(fail(f"print_config = {shown!r} should be true or false"))
    if shown:
        from lfdkit.config_tree import print_config

        print_config(cfg)
    hydra_cfg = HydraConfig.get()
    out = Path(hydra_cfg.runtime.output_dir)
    multirun = hydra_cfg.mode == RunMode.MULTIRUN
    global _RUN_DIR, _IN_PLACE
    _RUN_DIR, _IN_PLACE = out, multirun
    try:
        with claim(out):  # another live run in this dir: stop before touching its files
            remove_own(out / ERROR_FILE)  # left by an earlier run into this dir
            if multirun:
                stamp_job(Path(hydra_cfg.sweep.dir), out, hydra_cfg.job.num)
            try:
                node = to_plain(cfg)
                if multirun and figure_mode(node, multirun=True) != figure_mode(node):
                    node["report"]["figures"] = "overview"  # auto: a sweep's jobs draw one
                if "manipulation" in node:  # experiment=manipulation: its own study
                    from lfdkit.experiments.manipulation import run as run_manipulation

                    ending, value = run_manipulation(node, out), None
                else:
                    result = Pipeline.from_config(node, out).run(claim=False)  # held above
                    ending, value = headline(result.metrics), result.objective
            except RunInterrupted:
                raise
            except LfdError as err:
                _write_error(out, err)
                raise
            except Exception as err:  # a bug: it keeps its traceback, but not the sweep's end
                if not multirun:
                    raise
                log.exception("job %s crashed (%s in %s)", hydra_cfg.job.num, ERROR_FILE, out)
                _write_error(out, err)
                return None
    except RunInterrupted as stopped:
        # The whole multirun stops too: the user or the scheduler asked for it.
        print(f"lfdkit: interrupted: {one_line(stopped)}", file=sys.stderr)
        if stopped.checkpoint is not None:
            print(
                one_line(f"lfdkit: partial report in {out}; {_resume_hint(out)}"), file=sys.stderr
            )
        sys.exit(stopped.exit_code)
    except KeyboardInterrupt:  # the second Ctrl-C in GAN training: abort without saving
        print(one_line(_farewell("SIGINT")), file=sys.stderr)
        sys.exit(130)
    except LfdError as err:
        if not multirun:
            sys.exit(fail(str(err)))
        where = "" if isinstance(err, DirectoryInUse) else f" ({ERROR_FILE} in {out})"
        log.error("job %s failed%s: %s", hydra_cfg.job.num, where, err)
        return None
    finally:
        _RUN_DIR = None
    log.info("report in %s (%s)", out, ending)
    return value


#: The numbers the last line of a run shows, per section of ``metrics.json``.
HEADLINE = {
    "reproduction": ("mse", "dtw", "dca"),
    "generalisation": ("dca", "procrustes", "goal_error"),
    "robot": ("tracking_rms_mm", "demo_dca", "demo_procrustes"),
}
#: The re-planning numbers of the last log line (``metrics.json``: ``robot.online``).
REPLAN_HEADLINE = ("final_goal_error_mm", "shape_procrustes", "replan_ms_p99")


def headline(metrics: dict[str, Any]) -> str:
    """``reproduction mse=.. dtw=..; generalisation (affine) dca=..; robot (ur5e) ..``."""

    def numbers(node: dict[str, Any], keys: tuple[str, ...]) -> str:
        return " ".join(f"{k}={node[k]:.4g}" for k in keys if isinstance(node.get(k), (int, float)))

    parts = []
    for section, keys in HEADLINE.items():
        node = metrics.get(section)
        if not isinstance(node, dict):
            continue
        name = f" ({node['name']})" if "name" in node else ""
        parts.append(f"{section}{name} {numbers(node, keys)}")
    online = (metrics.get("robot") or {}).get("online")
    if isinstance(online, dict):  # the robot re-planned at every tick (robot.replan=...)
        parts.append(f"re-planning ({online.get('method')}) {numbers(online, REPLAN_HEADLINE)}")
    parts.append(f"generation {metrics['generation_ms']:.3f} ms")
    return "; ".join(parts)


def main(argv: list[str] | None = None) -> int | None:
    """The ``lfdkit`` command; SIGINT/SIGTERM outside GAN training end it with one line."""
    from lfdkit.interrupt import exit_on_signal

    with exit_on_signal(_farewell):
        try:
            return _main(list(sys.argv[1:] if argv is None else argv))
        except BrokenPipeError:  # the reader went away (lfdkit plugins gan | head)
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 0


#: Hydra's flags that take no value and leave the overrides to be run.
_RUN_FLAGS = ("-m", "--multirun")


#: Hydra's flags that show the config (with the next word), whose overrides the pre-check
#: composes as a run's.
_SHOW_FLAGS = ("-c", "--cfg", "-p", "--package")

#: Hydra's flags that take a value (the next word).
_VALUE_FLAGS = (
    "-c",
    "--cfg",
    "-p",
    "--package",
    "-i",
    "--info",
    "-cp",
    "--config-path",
    "-cn",
    "--config-name",
    "-cd",
    "--config-dir",
    "--experimental-rerun",
)


#: Hydra's flags that choose what it does, of which one at most may be given.
_MODES = {
    "-m": "--multirun",
    "--multirun": "--multirun",
    "-c": "--cfg",
    "--cfg": "--cfg",
    "-i": "--info",
    "--info": "--info",
    "-r": "--run",
    "--run": "--run",
    "-sc": "--shell-completion",
    "--shell-completion": "--shell-completion",
}


def _check_modes(argv: list[str]) -> None:
    """At most one of Hydra's mode flags (Hydra would raise with a traceback)."""
    given = list(dict.fromkeys(_MODES[word] for word in argv if word in _MODES))
    if len(given) > 1:
        raise ConfigError(
            f"give one of {', '.join(given)} at a time (e.g. lfdkit --cfg job OVERRIDES shows "
            "the config of a run; lfdkit -m OVERRIDES runs the sweep)"
        )


def _check_words(argv: list[str]) -> None:
    """A word that is neither a sub-command, an override, a flag nor a flag's value is a typo
    (Hydra would answer with its override grammar)."""
    from lfdkit.names import did_you_mean

    for index, word in enumerate(argv):
        if "=" in word or word.startswith(("-", "~", "+")):
            continue
        if index and argv[index - 1] in _VALUE_FLAGS:
            continue
        hint = did_you_mean(word, COMMANDS, "lfdkit ")
        if hint or index == 0:
            raise ConfigError(
                f"unknown command '{word}'.{hint} Commands: {', '.join(COMMANDS)} (the first "
                "word); a run takes overrides KEY=VALUE (lfdkit --help)"
            )
        raise ConfigError(f"'{word}' is not an override; give KEY=VALUE (lfdkit --help)")


def _check_group_sweep(key: str, values: list[str]) -> None:
    """Every option a sweep over the config group ``key`` names exists (``learner=gan,meen``)."""
    from lfdkit.config import PLUGIN_GROUPS, config_dir, group_options, how_to_add
    from lfdkit.names import did_you_mean

    if key not in PLUGIN_GROUPS and not (config_dir() / key).is_dir():
        return
    options = group_options(key)
    for value in values:
        if value not in options:
            hint = did_you_mean(value, options)
            raise ConfigError(
                f"Could not find '{key}/{value}' in the sweep {key}={','.join(values)}.{hint} "
                f"Available options: {options}{how_to_add(key, value)}"
            )


def _first_of_each_sweep(argv: list[str]) -> list[str] | None:
    """The overrides of ``argv`` with each sweep (``a=1,2``, ``range(..)``) cut to its first
    value, to check them all in one composition before Hydra starts; None when ``argv`` has
    other Hydra flags (``--help``, ``--cfg``) that Hydra must see as they are."""
    words, skip = [], False
    for arg in argv:  # --cfg job / --package X only show the config: check its overrides too
        if skip:
            skip = False
        elif arg in _SHOW_FLAGS:
            skip = True
        elif arg != "--resolve":
            words.append(arg)
    if any(arg.startswith("-") and arg not in _RUN_FLAGS for arg in words):
        return None
    argv = words
    overrides = [arg for arg in argv if arg not in _RUN_FLAGS]
    if len(overrides) == len(argv):
        return overrides
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except HydraException as err:
        raise ConfigError(" ".join(str(err).split())) from err
    first = []
    for override, text in zip(parsed, overrides, strict=True):
        if override.is_sweep_override():
            if override.is_hydra_override():  # the sweeper's own search spaces (Optuna)
                continue
            try:
                values = list(override.sweep_string_iterator())
            except (HydraException, ValueError):
                continue  # a search space (interval, tag) only the sweeper understands
            if not values:
                continue
            _check_group_sweep(override.get_key_element(), values)
            first.append(f"{override.get_key_element()}={values[0]}")
        else:
            first.append(text)
    return first


def _main(argv: list[str]) -> int | None:
    if argv in (["--version"], ["-V"]):  # lfdkit's own (Hydra's --version names Hydra's)
        from lfdkit import __version__

        print(f"lfdkit {__version__}")
        return 0
    if argv and argv[0] in COMMANDS:
        module, _, function = COMMANDS[argv[0]].partition(":")
        try:
            handler = getattr(importlib.import_module(module), function)
            return handler(argv[1:])
        except LfdError as err:
            return fail(str(err))
    import hydra

    from lfdkit.config import compose_checked, config_dir, prepare_options

    try:
        folder = config_dir()
        _check_modes(argv)
        _check_words(argv)
        prepare_options(argv)  # the plugins' options, which Hydra composes from
        overrides = _first_of_each_sweep(argv)
        if overrides is not None:
            compose_checked(overrides)  # a bad override: one line and exit 2, before Hydra's
    except LfdError as err:
        return fail(str(err))
    from lfdkit.experiments.launchers import sweep_failures_reported

    sys.argv = [sys.argv[0], *argv]
    with sweep_failures_reported():
        hydra.main(config_path=str(folder), config_name="config", version_base="1.3")(run_job)()
    return 0


if __name__ == "__main__":
    sys.exit(main())
