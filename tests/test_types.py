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
