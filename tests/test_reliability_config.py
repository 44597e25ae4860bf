"""Fault: hostile config values. Every field of every registered plugin, and the top-level
keys, fuzzed with NaN, inf, negative, huge and wrong-type values: building the plugin either
works or raises an LfdError with one line; never a traceback (OverflowError, MemoryError,
numpy's or torch's own errors).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lfdkit import Pipeline, compose
from lfdkit.config import to_plain
from lfdkit.discovery import load_plugins
from lfdkit.errors import ConfigError, LfdError
from lfdkit.registry import ALL, MAX_SEED, config_of

load_plugins()

#: (kind, plugin name, parameter) for every config field of every registered plugin.
FIELDS = [
    (kind, name, field.name)
    for kind, registry in ALL.items()
    for name in registry.names()
    for field in dataclasses.fields(config_of(registry.get(name)))
]

NUMBERS = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, -1, -1.0, 0, 0.0, 1e300, -1e300, 10**25]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**100), 2**100),
)
#: Anything a YAML value or a Hydra override can be.
VALUES = st.recursive(
    st.one_of(NUMBERS, st.none(), st.booleans(), st.text(max_size=4)),
    lambda inner: st.lists(inner, max_size=4),
    max_leaves=6,
)

FUZZ = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def unusable(key: str, value: Any) -> bool:
    """Whether numpy or torch would choke on ``value`` (the oracle, written apart from the
    registry's check): a NaN or inf anywhere, an integer beyond int64, a seed outside uint32."""
    if isinstance(value, list):
        return any(unusable(key, v) for v in value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    if key.endswith("seed") and not 0 <= value < 2**32:
        return True
    return not math.isfinite(value) if isinstance(value, float) else abs(value) >= 2**63


def one_line(error: LfdError) -> None:
    message = str(error)
    assert message.strip() and "\n" not in message, repr(message)


def test_every_plugin_has_fields_to_fuzz() -> None:
    fuzzed = {(kind, name) for kind, name, _ in FIELDS}
    assert ("robot", "kinematic") in fuzzed and ("learner", "gan") in fuzzed
    assert len(FIELDS) > 80


@pytest.mark.parametrize(("kind", "name", "key"), FIELDS, ids=lambda v: str(v))
@FUZZ
@given(value=VALUES)
def test_a_hostile_value_builds_or_fails_with_one_line(
    kind: str, name: str, key: str, value: Any
) -> None:
    try:
        ALL[kind].build(name, {key: value})
    except LfdError as error:
        one_line(error)
    else:
        assert not unusable(key, value), f"{kind} '{name}' accepted {key}={value!r}"


@pytest.mark.parametrize(
    ("kind", "name", "params", "needle"),
    [
        ("dataset", "handwriting", {"seed": -1}, "'seed' = -1 should be an integer in"),
        ("learner", "gan", {"seed": 10**25}, "should be an integer in [0, 4294967295]"),
        ("robot", "kinematic", {"scale": math.inf}, "'scale' = inf is not a finite number"),
        ("robot", "ur5e", {"origin": [math.nan, 0, 1]}, "(element 0) is not a finite number"),
        ("robot", "kinematic", {"orientation_deg": [0, math.nan, 0]}, "(element 1)"),
        ("learner", "gmr", {"n_iter": 10**25}, "does not fit in 64 bits"),
        ("dataset", "handwriting", {"size_mm": 0}, "size_mm"),
    ],
)
def test_values_that_broke_before_name_the_key(
    kind: str, name: str, params: dict[str, Any], needle: str
) -> None:
    with pytest.raises(ConfigError) as caught:
        ALL[kind].build(name, params)
    assert needle in str(caught.value)
    one_line(caught.value)


BASE = to_plain(
    compose(
        ["learner=mean", "generaliser=none", "robot=none", "preprocess=planar", "dataset.n_demos=2"]
    )
)
TOP_LEVEL = ["seed", "split.n_test", "timing_repeats", "label", "objective", "metrics"]


@pytest.mark.parametrize("key", TOP_LEVEL)
@FUZZ
@given(value=VALUES)
def test_a_hostile_top_level_value_builds_or_fails_with_one_line(key: str, value: Any) -> None:
    node = copy.deepcopy(BASE)
    parent, _, leaf = key.rpartition(".")
    (node[parent] if parent else node)[leaf] = value
    try:
        Pipeline.from_config(node).validate()
    except LfdError as error:
        one_line(error)


def test_the_seed_range_is_the_one_numpy_takes() -> None:
    import numpy as np

    np.random.seed(MAX_SEED)
    with pytest.raises(ValueError):
        np.random.seed(MAX_SEED + 1)


# -- class 11: what the config and the data's shape decide is checked before training ------

GAN_TASK = ["learner=gan", "generaliser=affine", "preprocess=planar", "dataset.n_demos=2"]


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        (
            [*GAN_TASK, "robot=none", "task.start=[0,40]", "task.goal=[30,0,5]"],
            "task.goal = [30, 0, 5] needs 2 coordinates",
        ),
        ([*GAN_TASK, "robot=none", "task.start=[0,40]"], "give both task.start and task.goal"),
        (
            [
                *GAN_TASK,
                "robot=none",
                "task.start=[0,40]",
                "task.goal=[1,2]",
                "task.via_points=[[1,nan]]",
            ],
            "task.via_points[0]",
        ),
        (
            [*GAN_TASK, "robot=kinematic", "task.start=[0,40]", "task.goal=[9000,0]"],
            "task.goal = [9000.0, 0.0]: robot 'kinematic': 1 of 1 points are out of reach",
        ),
        (
            [*GAN_TASK, "robot=kinematic", "task.stretch=400"],
            "robot 'kinematic': 1 of 1 points are out of reach",
        ),
        (["learner=gan", "generaliser=none", "robot=none", "label=Q"], "label='Q' is not in"),
        (["learner=gan", "generaliser=none", "robot=none", "split.n_test=7"], "split.n_test=7"),
    ],
)
def test_bad_task_label_or_split_stops_before_training(
    cfg, monkeypatch: pytest.MonkeyPatch, overrides: list[str], needle: str
) -> None:
    from lfdkit.learners.gan.learner import GanLearner

    def no_training(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("the GAN trained before the config was checked")

    monkeypatch.setattr(GanLearner, "fit", no_training)
    with pytest.raises(LfdError) as caught:
        Pipeline.from_config(cfg(*overrides)).fit()
    assert needle in str(caught.value)
    one_line(caught.value)
