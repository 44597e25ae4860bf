"""``lfdkit record KEY=VALUE ...``: the recorder's options as overrides, like every other
command's; the flags still work."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lfdkit.cli import main
from lfdkit.record_overrides import to_flags


@pytest.mark.parametrize(
    "words,flags",
    [
        (
            ["task=lift", "n_demos=10", "out=r/lift.hdf5"],
            ["--task", "lift", "--n-demos", "10", "r/lift.hdf5"],
        ),
        (
            ["out=r", "labels=[A,G]", "origin=[0,0,0.9]"],
            ["r", "--labels", "A", "G", "--origin", "0", "0", "0.9"],
        ),
        (["overwrite=true", "include_failed=false"], ["--overwrite"]),
        (["robot.max_speed=0.1"], ["--set", "max_speed=0.1"]),
        (
            ["r", "--labels", "L", "--set", "max_speed=0.1", "seed=3"],
            ["r", "--labels", "L", "--set", "max_speed=0.1", "--seed", "3"],
        ),
    ],
)
def test_overrides_become_the_recorders_flags(words: list[str], flags: list[str]) -> None:
    assert to_flags(words) == flags


def test_overrides_and_flags_record_the_same_demonstrations(tmp_path: Path) -> None:
    common = ["robot=kinematic", "labels=[L]", "n_demos=2", "spike_rate=0.0", "seed=4"]
    assert main(["record", f"out={tmp_path / 'keys'}", *common]) == 0
    flags = [
        "--robot",
        "kinematic",
        "--labels",
        "L",
        "--n-demos",
        "2",
        "--spike-rate",
        "0.0",
        "--seed",
        "4",
    ]
    assert main(["record", str(tmp_path / "flags"), *flags]) == 0
    names = sorted(p.name for p in (tmp_path / "keys").glob("*.npz"))
    assert names == ["L_00.npz", "L_01.npz"]
    for name in names:
        with np.load(tmp_path / "keys" / name) as keys, np.load(tmp_path / "flags" / name) as ref:
            np.testing.assert_array_equal(keys["positions"], ref["positions"])


def test_a_bad_value_given_as_an_override_is_one_line(tmp_path: Path, capsys) -> None:
    assert main(["record", f"out={tmp_path}", "robot=kinematic", "n_demos=0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "n-demos" in err.replace("_", "-")


def test_help_usage_and_errors_spell_the_options_as_keys(tmp_path: Path, capsys) -> None:
    """The README writes ``lfdkit record out=... n_demos=4``: what the command prints of its
    options says the same, for both recorders."""
    from lfdkit.record_overrides import spell_keys

    for argv in (["record", "--help"], ["record", "task=lift", "--help"]):
        with pytest.raises(SystemExit):
            main(argv)
        printed = capsys.readouterr().out
        assert "n_demos=N_DEMOS" in printed and "overwrite=true" in printed
        assert "--n-demos" not in printed and "--overwrite" not in printed
    assert "robot.KEY=VALUE" in spell_keys("[--set KEY=VALUE]")
    assert spell_keys("[--origin X Y Z] [--labels LABELS [LABELS ...]]") == (
        "[origin=[X,Y,Z]] [labels=[LABELS,...]]"
    )
    assert spell_keys("--seed 5 with --n-demos 3; give a smaller --seed") == (
        "seed=5 with n_demos=3; give a smaller seed"
    )
    assert spell_keys("e.g. --out lift.hdf5 (lfdkit record --task lift --help)") == (
        "e.g. out=lift.hdf5 (lfdkit record task=lift --help)"
    )
    (tmp_path / "old.hdf5").write_bytes(b"")
    assert main(["record", "task=lift", f"out={tmp_path / 'old.hdf5'}"]) == 2
    assert "exists; pass overwrite=true to replace it" in capsys.readouterr().err
