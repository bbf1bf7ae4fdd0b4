"""The wire formats: sim-time stamps and the ground-truth vector, exact both ways."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from arms_cell.interfaces.ground_truth import COLUMNS, WIDTH, GroundTruth
from arms_cell.interfaces.stamps import NS_PER_S, ns_of_step, step_of_stamp


@dataclasses.dataclass
class Stamp:
    sec: int
    nanosec: int


@pytest.mark.parametrize("dt", [1e-3, 5e-4, 2e-3, 1e-4])
def test_stamps_carry_their_step_exactly(dt: float) -> None:
    steps = np.unique(np.random.default_rng(5).integers(0, 10**8, 2000)).tolist() + [0, 1, 999, 1000, 1001]
    for step in steps:
        ns = ns_of_step(step, dt)
        assert step_of_stamp(Stamp(ns // NS_PER_S, ns % NS_PER_S), dt) == step


def sample_truth(seed: int) -> GroundTruth:
    rng = np.random.default_rng(seed)
    return GroundTruth(
        step=int(rng.integers(0, 10**7)), guide_error=float(rng.normal()) if seed % 2 else math.nan,
        links_intact=int(rng.integers(0, 80)), pulling_speed=float(rng.random()), damage_events=int(rng.integers(9)),
        links_cut=int(rng.integers(80)), links_broken=int(rng.integers(3)), torque_clamps_cutting=int(rng.integers(9)),
        torque_clamps_pulling=int(rng.integers(9)), damage_max_depth=float(rng.random()),
        knife_position=tuple(rng.normal(size=3).tolist()), pulling_position=tuple(rng.normal(size=3).tolist()),
        limit_crossings_cutting=int(rng.integers(5)), limit_crossings_pulling=int(rng.integers(5)),
        face_clearance=float(rng.random()) if seed % 3 else math.nan)


def differing_fields(a: GroundTruth, b: GroundTruth) -> list[str]:
    """The fields in which ``a`` and ``b`` differ, in value or type (NaN equal to NaN)."""

    def same(x: object, y: object) -> bool:
        if isinstance(x, tuple) and isinstance(y, tuple):
            return len(x) == len(y) and all(map(same, x, y))
        nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
        return type(x) is type(y) and (nan or x == y)

    return [f.name for f, x, y in zip(dataclasses.fields(a), dataclasses.astuple(a), dataclasses.astuple(b))
            if not same(x, y)]


@pytest.mark.parametrize("seed", range(6))
def test_ground_truth_round_trips_and_its_columns_match(seed: int) -> None:
    truth = sample_truth(seed)
    vector = truth.encode()
    assert len(vector) == WIDTH
    again = GroundTruth.decode(vector + [123.0])  # a later layout may append values
    assert differing_fields(again, truth) == []
    for name, column in COLUMNS.items():
        expected = getattr(truth, name)
        got = vector[column]
        assert (list(expected) if isinstance(column, slice) else [expected]) == pytest.approx(
            got if isinstance(column, slice) else [got], nan_ok=True)
    # None exactly off the object (NaN: the even seeds), the value otherwise
    assert truth.guide_error_or_none == (None if seed % 2 == 0 else truth.guide_error)
    assert truth.face_clearance_or_none == (None if seed % 3 == 0 else truth.face_clearance)


def test_a_short_ground_truth_is_refused() -> None:
    with pytest.raises(ValueError, match=f"{WIDTH} needed"):
        GroundTruth.decode([0.0] * (WIDTH - 1))
