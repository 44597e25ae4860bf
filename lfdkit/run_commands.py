"""``lfdkit show RUN_DIR`` and ``lfdkit eval RUN_DIR [KEY=VALUE ...]``: a finished run read back.

* ``show``: what a run dir holds, in a few lines: its status, the config's choices (the option
  of every config group, and the command line's overrides when Hydra kept them), the main
  metrics, its files and its figures.
* ``eval``: the run's learner (its ``learner/`` checkpoint, with its fitted preprocessing)
  scored on other data: the overrides change only what is scored against (``dataset=lasa
  dataset.shape=Sshape``, ``dataset.seed=1``, ``split.n_test=2``, ``label=...``,
  ``metrics=[dtw,dca]``); ``out=FILE.json`` also writes the scores there.

A missing folder, a folder that is not a run dir, and a run that did not finish each give one
line saying so.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.errors import CheckpointError, ConfigError, DataError, OutputError
from lfdkit.reading import read_yaml
from lfdkit.rundir import (
    CONFIG_FILE,
    ERROR_FILE,
    FIGURES_DIR,
    HYDRA_DIR,
    LEARNER_DIR,
    METRICS_FILE,
    PREPROCESS_STATE,
    names_a_folder,
)

#: The config groups ``show`` names the choice of, in pipeline order.
GROUPS = ("dataset", "preprocess", "representation", "learner", "generaliser", "robot", "logger")
#: What ``eval`` may change: the data it scores against and how (everything else is the run's).
EVAL_KEYS = ("dataset", "split", "label", "metrics")
#: What a run dir must hold for ``eval`` (written by every finished run).
EVAL_NEEDS = (CONFIG_FILE, METRICS_FILE, PREPROCESS_STATE, LEARNER_DIR)


def _run_dir(argv: list[str], usage: str) -> tuple[Path, list[str]]:
    """The run dir named first in ``argv`` (and the rest), checked to be one."""
    words = [a for a in argv[1:] if "=" not in a]
    if not argv or words or not names_a_folder(argv[0]):
        raise ConfigError(f"usage: {usage}")
    run_dir = Path(argv[0])
    if not run_dir.is_dir():
        raise ConfigError(f"{run_dir}: no such run dir (give the folder a run wrote)")
    if not any((run_dir / name).is_file() for name in (CONFIG_FILE, METRICS_FILE, ERROR_FILE)):
        raise ConfigError(
            f"{run_dir} is not an lfdkit run dir: it holds none of {CONFIG_FILE}, "
            f"{METRICS_FILE}, {ERROR_FILE} (a multirun's jobs are its subfolders)"
        )
    return run_dir, argv[1:]


def _hydra_runtime(run_dir: Path) -> dict[str, Any]:
    """``hydra.runtime`` of the run's ``.hydra/hydra.yaml`` (its ``choices``, its ``cwd``); empty
    where the run dir has none or it cannot be read."""
    try:
        runtime = read_yaml(run_dir / HYDRA_DIR / "hydra.yaml")["hydra"]["runtime"]
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    return runtime if isinstance(runtime, dict) else {}


def _choices(run_dir: Path) -> dict[str, str]:
    """The option of every config group: Hydra's record of its choices when the run dir has
    one (preset names such as ``gan_paper``), else the plugin names of ``config.yaml``."""
    try:
        chosen = dict(_hydra_runtime(run_dir).get("choices") or {})
    except (ValueError, TypeError):
        chosen = {}
    try:
        cfg = read_yaml(run_dir / CONFIG_FILE)
    except (OSError, ValueError):
        cfg = {}
    cfg = cfg if isinstance(cfg, dict) else {}
    found = {}
    for group in (*GROUPS, "experiment", "debug"):
        value = chosen.get(group)
        if value is None and isinstance(cfg.get(group), dict):
            value = cfg[group].get("name")
        if value is not None:
            found[group] = str(value)
    return found


def _overrides(run_dir: Path) -> list[str]:
    try:
        words = read_yaml(run_dir / HYDRA_DIR / "overrides.yaml")
    except (OSError, ValueError):
        return []
    return [str(word) for word in words] if isinstance(words, list) else []


def _size(path: Path) -> str:
    total: float = (
        sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
        if path.is_dir()
        else path.stat().st_size
    )
    for unit in ("B", "kB", "MB", "GB"):
        if total < 1000 or unit == "GB":
            return f"{total:.0f} {unit}" if unit == "B" else f"{total:.1f} {unit}"
        total /= 1000
    raise AssertionError("unreachable")


def _manipulation_lines(node: Any) -> list[str]:
    """``experiment=manipulation``'s success per task and learner (``success   Lift: gan
    44/50 (88 %), ...``) and its wall time; none for another run."""
    if not isinstance(node, dict) or not isinstance(node.get("table"), list):
        return []
    by_task: dict[str, list[str]] = {}
    for row in node["table"]:
        if not isinstance(row, dict) or not {"task", "learner", "successes", "n"} <= set(row):
            continue
        rate = f" ({100 * row['successes'] / row['n']:.0f} %)" if row["n"] else ""
        by_task.setdefault(str(row["task"]), []).append(
            f"{row['learner']} {row['successes']}/{row['n']}{rate}"
        )
    lines = [f"success   {task}: {', '.join(cells)}" for task, cells in by_task.items()]
    if isinstance(node.get("wall_s"), (int, float)):
        lines.append(f"time      {node['wall_s']:.0f} s in all (summary.md: intervals, fit times)")
    return lines


def describe(run_dir: Path) -> list[str]:
    """The lines ``lfdkit show`` prints for ``run_dir``."""
    from lfdkit.cli import headline
    from lfdkit.report import COMPLETE, NOT_FINISHED, read_metrics

    metrics, state = read_metrics(run_dir)
    status = state if state == COMPLETE else f"{state}: {NOT_FINISHED.get(state, state)}"
    lines = [f"run       {run_dir} ({status})"]
    error = run_dir / ERROR_FILE
    if error.is_file() and not error.is_symlink():  # why the run stopped, in its own words
        lines.append(f"error     {error.read_text(errors='replace').strip()[:300]}")
    choices = _choices(run_dir)
    if choices:
        lines.append("config    " + " ".join(f"{k}={v}" for k, v in choices.items()))
    overrides = _overrides(run_dir)
    if overrides:
        lines.append("overrides " + " ".join(overrides))
    if metrics is not None:
        if state == COMPLETE and "generation_ms" in metrics:
            lines.append("metrics   " + headline(metrics))
        lines += _manipulation_lines(metrics.get("manipulation"))
        learner = metrics.get("learner") or {}
        trained = (
            [f"{learner['epochs']} epochs ({learner.get('stopped')})"]
            if "epochs" in learner
            else []
        )
        if isinstance(metrics.get("fit_seconds"), (int, float)):
            trained.append(f"fit {metrics['fit_seconds']:.3g} s")
        if trained:
            lines.append("learner   " + ", ".join(trained))
        if "interrupted" in metrics:
            resume = (metrics["interrupted"] or {}).get("resume")
            lines.append(f"resume    lfdkit ... {resume}" if resume else "resume    no checkpoint")
    files = sorted(
        p for p in run_dir.iterdir() if not p.name.startswith(".") and p.name != FIGURES_DIR
    )
    lines.append(
        "files     " + ", ".join(f"{p.name}{'/' if p.is_dir() else ''} ({_size(p)})" for p in files)
    )
    figures = sorted(p.name for p in (run_dir / FIGURES_DIR).glob("*.png"))
    lines.append(f"figures   {', '.join(figures) if figures else 'none'}")
    return lines


def show(argv: list[str]) -> int:
    """``lfdkit show RUN_DIR``: print :func:`describe`."""
    if any(arg in ("-h", "--help") for arg in argv):
        print("usage: lfdkit show RUN_DIR  (a summary of a run dir: config, metrics, files)")
        return 0
    run_dir, rest = _run_dir(argv, "lfdkit show RUN_DIR")
    if rest:
        raise ConfigError(f"lfdkit show takes only RUN_DIR, not {' '.join(rest)}")
    print("\n".join(describe(run_dir)))
    return 0


def eval_config(run_cfg: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """The run's config with ``overrides`` applied: a group choice (``dataset=lasa``) takes
    that option's node from ``conf/``, then each ``key=value`` sets a value (YAML-parsed)."""
    import copy

    import yaml
    from omegaconf import OmegaConf

    from lfdkit.config import compose, to_plain

    cfg = copy.deepcopy(run_cfg)
    pairs = []
    for word in overrides:
        key, sep, value = word.partition("=")
        top = key.split(".", 1)[0]
        if not sep or not key:
            raise ConfigError(f"'{word}' is not an override; give KEY=VALUE")
        if top not in EVAL_KEYS:
            raise ConfigError(
                f"lfdkit eval scores the run's learner on other data: it changes only "
                f"{', '.join(EVAL_KEYS)} (and out=FILE), not '{key}'"
            )
        pairs.append((key, value))
    chosen = [value for key, value in pairs if key == "dataset"]
    if chosen:  # a group choice: that option's node, as the run would compose it
        keys = [f"{key}={value}" for key, value in pairs if key.startswith("dataset.")]
        cfg["dataset"] = to_plain(compose([f"dataset={chosen[-1]}", *keys])["dataset"])
    node = OmegaConf.create(cfg)
    for key, value in pairs:
        if key != "dataset" and not (chosen and key.startswith("dataset.")):
            OmegaConf.update(node, key, yaml.safe_load(value), merge=False, force_add=True)
    result = to_plain(node)
    assert isinstance(result, dict)
    return result


def _anchored(dataset: dict[str, Any], run_dir: Path) -> dict[str, Any]:
    """``dataset`` with a relative ``path`` taken from the folder the run was started in
    (Hydra's ``runtime.cwd``), so ``lfdkit eval RUN_DIR`` finds the run's own data from
    anywhere; unchanged where the path is absolute or that folder is not on record."""
    path = dataset.get("path")
    if not isinstance(path, str) or not path or Path(path).is_absolute():
        return dataset
    origin = _hydra_runtime(run_dir).get("cwd")
    if not isinstance(origin, str) or not origin:
        return dataset
    return {**dataset, "path": str(Path(origin) / path)}


def _references(
    pipeline: Any, cfg: dict[str, Any], label: str | None, n_points: int, n_dims: int
) -> np.ndarray:
    """The demonstrations ``cfg`` names, of class ``label`` (of their only class when they
    have no such class), held out by ``split.n_test`` when it is set, through the run's
    fitted preprocessing and back to dataset units, resampled to ``n_points``."""
    from lfdkit.config import plugin_params
    from lfdkit.filters.resample import resample_demo
    from lfdkit.pipeline import split_demos
    from lfdkit.registry import DATASETS

    demos = DATASETS.build(*plugin_params("dataset", cfg["dataset"])).load()
    if demos.n_dims != n_dims:
        raise DataError(
            f"the data scored against is {demos.n_dims}-D but the run learnt {n_dims}-D "
            "trajectories (its dataset's); give data of the run's dimensions"
        )
    n_test = int((cfg.get("split") or {}).get("n_test") or 0)
    _, test = split_demos(demos, n_test)
    chosen = test if test is not None else demos
    labels = [str(x) for x in chosen.labels]
    if label is not None and label in labels:
        chosen = chosen.with_label(label)
    elif len(labels) != 1:
        raise DataError(
            f"the data scored against has no class {label!r} and several others ({labels}); "
            "choose one with label=... or a dataset of one class"
        )
    cleaned = pipeline.chain.transform(chosen)
    return np.stack(
        [
            resample_demo(d.with_positions(pipeline.chain.inverse(d.positions)), n_points).positions
            for d in cleaned
        ]
    )


def evaluate(run_dir: Path, overrides: list[str], trust_plugins: bool = False) -> dict[str, Any]:
    """The scores of ``run_dir``'s learner on the data the ``overrides`` name (see the module
    doc): ``{"run_dir", "label", "dataset", "n_references", "scores": {metric: mean}}``.
    ``trust_plugins``: import the plugins the run's config lists (their code runs)."""
    from lfdkit.evaluation import score
    from lfdkit.pipeline import Pipeline
    from lfdkit.registry import METRICS
    from lfdkit.report import COMPLETE, NOT_FINISHED, status

    missing = [name for name in EVAL_NEEDS if not (run_dir / name).exists()]
    state = status(run_dir)
    if state != COMPLETE:
        raise CheckpointError(
            f"{run_dir} {NOT_FINISHED.get(state, state)}: not a finished run to score"
        )
    if missing:
        raise CheckpointError(
            f"{run_dir} lacks {', '.join(missing)}: the run dir is incomplete (copy the whole folder)"
        )
    opt_in = f"add trust_plugins=true (lfdkit eval {run_dir} trust_plugins=true ...)"
    pipeline = Pipeline.from_run_dir(run_dir, trust_plugins=trust_plugins, opt_in=opt_in)
    cfg = eval_config(pipeline.cfg, overrides)
    if not any(word.startswith(("dataset=", "dataset.path=")) for word in overrides):
        cfg["dataset"] = _anchored(cfg["dataset"], run_dir)  # the run's own data
    wanted = cfg.get("label")
    label = pipeline.label if wanted is None else str(wanted)
    generated = pipeline.generate(label)
    references = _references(pipeline, cfg, label, generated.n_points, generated.n_dims)
    names = cfg.get("metrics") or []
    if not isinstance(names, list) or not names:
        raise ConfigError(f"metrics = {names!r} should be a list of metric names")
    metrics = {str(name): METRICS.build(str(name)) for name in names}
    return {
        "run_dir": str(run_dir),
        "label": label,
        "dataset": cfg["dataset"],
        "split": cfg.get("split"),
        "n_references": len(references),
        "scores": score(metrics, generated.positions, references),
    }


def eval_main(argv: list[str]) -> int:
    """``lfdkit eval RUN_DIR [KEY=VALUE ...]``: print the scores (and write them to
    ``out=FILE``)."""
    from lfdkit.report import write_json_atomic

    usage = (
        "lfdkit eval RUN_DIR [dataset=... dataset.KEY=... split.n_test=N label=L metrics=[..] "
        "out=FILE trust_plugins=true]"
    )
    if any(arg in ("-h", "--help") for arg in argv):
        print(f"usage: {usage}")
        return 0
    run_dir, rest = _run_dir(argv, usage)
    out = [word.partition("=")[2] for word in rest if word.startswith("out=")]
    trust = [word.partition("=")[2] for word in rest if word.startswith("trust_plugins=")]
    if trust and trust[-1].lower() not in ("true", "false"):
        raise ConfigError(f"trust_plugins = {trust[-1]!r} should be true or false")
    words = [w for w in rest if not w.startswith(("out=", "trust_plugins="))]
    result = evaluate(run_dir, words, trust_plugins=bool(trust) and trust[-1].lower() == "true")
    dataset = result["dataset"]
    shown = " ".join(f"{k}={v}" for k, v in dataset.items() if k in ("name", "shape", "path"))
    print(
        f"eval {run_dir}: label {result['label']!r} against {result['n_references']} "
        f"demonstrations of {shown}"
    )
    for name, value in result["scores"].items():
        print(f"  {name:<12} {value:.6g}")
    if out:
        target = Path(out[-1])
        if not out[-1] or target.exists() or target.is_symlink():
            raise OutputError(
                f"out={out[-1]!r}: give the path of a new file (lfdkit eval never writes over "
                "anything)"
            )
        try:
            write_json_atomic(target, result)
        except OutputError:
            raise
        except OSError as err:
            raise OutputError(f"cannot write {target} ({err.strerror or err})") from err
        print(f"written to {target}")
    return 0
