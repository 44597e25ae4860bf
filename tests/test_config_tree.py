"""``print_config=true`` prints the composed config as a tree before the run starts."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from conftest import run_cli

from lfdkit.config_tree import ordered, plain_tree, print_config


def test_plain_tree_puts_the_groups_first_with_their_yaml_indented(cfg) -> None:
    config = cfg("learner=mean", "seed=3")
    text = plain_tree(config)
    lines = text.splitlines()
    assert lines[0] == "config"
    branches = [
        line.strip() for line in lines if line.startswith("  ") and not line.startswith("   ")
    ]
    assert branches[:7] == [
        "dataset",
        "preprocess",
        "representation",
        "learner",
        "generaliser",
        "robot",
        "logger",
    ]
    assert "  seed: 3" in lines and "  print_config: false" in lines
    learner = lines.index("  learner")
    assert lines[learner + 1] == "      name: mean"


def test_ordered_keeps_the_other_keys_in_composed_order() -> None:
    assert ordered({"seed": 0, "learner": {}, "label": None, "dataset": {}}) == [
        "dataset",
        "learner",
        "seed",
        "label",
    ]


@pytest.mark.parametrize("use_rich", [False, True])
def test_print_config_writes_every_top_level_key(cfg, use_rich: bool) -> None:
    if use_rich:
        pytest.importorskip("rich")
    config = cfg()
    out = io.StringIO()
    print_config(config, out, use_rich=use_rich)
    text = out.getvalue()
    for key in config:
        assert key in text
    assert "name: handwriting" in text


def test_the_cli_prints_the_tree_only_when_asked(tmp_path: Path) -> None:
    shown = run_cli(["print_config=true", "metrics=[dtw]"], tmp_path)
    assert shown.returncode == 0, shown.stderr
    assert shown.stdout.startswith("config") and "name: mean" in shown.stdout
    quiet = run_cli(["metrics=[dtw]"], tmp_path)
    assert quiet.returncode == 0 and "name: mean" not in quiet.stdout
