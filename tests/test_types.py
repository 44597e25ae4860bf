from __future__ import annotations

import numpy as np
import pytest

from lfdkit.errors import DataError
from lfdkit.types import Demonstration, DemoSet


def test_demonstration_validates() -> None:
    demo = Demonstration.from_positions(np.zeros((5, 2)), label=7)
    assert demo.n_points == 5 and demo.n_dims == 2 and demo.label == "7"
    bad = np.zeros((5, 2))
    bad[3, 1] = np.nan
    with pytest.raises(DataError, match="NaN or inf at point 3"):
        Demonstration.from_positions(bad, source="x.csv")
    with pytest.raises(DataError, match="at least 2 points"):
        Demonstration.from_positions(np.zeros((1, 2)))
    with pytest.raises(DataError, match="strictly increasing"):
        Demonstration(np.zeros((3, 2)), np.array([0.0, 0.0, 1.0]))
    with pytest.raises(DataError, match="3 time stamps for 4 points"):
        Demonstration(np.zeros((4, 2)), np.arange(3.0))


def test_demoset_validates_and_groups() -> None:
    a = Demonstration.from_positions(np.zeros((4, 2)), label="a")
    b = Demonstration.from_positions(np.ones((4, 2)), label="b")
    demos = DemoSet((a, b, a))
    assert demos.labels == ["a", "b"] and len(demos.with_label("a")) == 2
    assert demos.stack().shape == (3, 4, 2)
    with pytest.raises(DataError, match="no demonstration labelled 'c'"):
        demos.with_label("c")
    with pytest.raises(DataError, match="mixes dimensions"):
        DemoSet((a, Demonstration.from_positions(np.zeros((4, 3)))))
    with pytest.raises(DataError, match="holds no demonstrations"):
        DemoSet(())
    with pytest.raises(DataError, match="resample"):
        DemoSet((a, Demonstration.from_positions(np.zeros((6, 2))))).stack()


@pytest.mark.parametrize(
    "positions,times,message",
    [
        ([[0.0, 1.0], [np.inf, 2.0], [3.0, 4.0]], None, "NaN or inf at point 1"),
        ([[0.0, 1.0], [2.0, 3.0], [4.0, -np.inf]], None, "NaN or inf at point 2"),
        ([[0.0, 1.0], [2.0, 3e101], [4.0, 5.0]], None, "magnitude 3e\\+101"),
        ([[1e-101, 0.0], [0.0, 0.0], [0.0, 0.0]], None, "magnitude 1e-101"),
        ([[1.0, 1.0], [1.0, 1.0 + 2e-16], [1.0, 1.0]], None, None),  # a spread of 2e-16 is fine
        ([[7.0, 7.0], [7.0, 7.0], [7.0, 7.0]], None, None),  # no spread at all is fine too
        ([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], [0.0, np.nan, 1.0], "strictly increasing"),
        ([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], [0.0, 0.5, np.inf], "strictly increasing"),
        ([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], [-np.inf, 0.5, 1.0], "strictly increasing"),
        ([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], [0.0, 1.0, 0.5], "strictly increasing"),
    ],
)
def test_every_check_of_a_demonstration_holds(positions, times, message) -> None:
    """The one-pass checks (maximum, minimum, ordered time stamps) miss nothing."""
    times = np.linspace(0.0, 1.0, len(positions)) if times is None else np.array(times)
    if message is None:
        Demonstration(np.array(positions), times)
        return
    with pytest.raises(DataError, match=message):
        Demonstration(np.array(positions), times)


def test_a_trusted_demonstration_holds_the_arrays_as_given() -> None:
    positions, times = np.ones((4, 2)), np.linspace(0.0, 2.0, 4)
    trusted = Demonstration.trusted(positions, times, 7, "mm", "mean:7")
    checked = Demonstration(positions, times, 7, "mm", "mean:7")
    assert trusted.positions is positions and trusted.times is times
    assert (trusted.label, trusted.units, trusted.source) == ("7", "mm", "mean:7")
    for name in ("positions", "times"):  # the same demonstration, only the checks skipped
        np.testing.assert_array_equal(getattr(trusted, name), getattr(checked, name))
