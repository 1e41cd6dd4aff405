"""uav_reason_codes (read from the cost's violation flags) against reason_codes of the reason strings."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.envs.info import reason_codes, uav_reason_codes


def _random_fleets(name: str, pop: int, seed: int):
    sc = ue.load_scenario(name)
    prob = ue.PlanningProblem(sc, encoding="free")
    X = np.random.default_rng(seed).uniform(prob.lower, prob.upper, (pop, prob.dim))
    return ue.PathCost(sc)(prob.decode(X))


@pytest.mark.parametrize("name", ["paper-three", "city-fleet"])
def test_codes_from_the_flags_equal_the_codes_of_the_strings(name):
    res = _random_fleets(name, 200, 3)
    want = reason_codes(res.per_uav_reason)
    assert (want > 0).any() and len(np.unique(want)) > 3  # random fleets violate several categories
    got = uav_reason_codes(res)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(got, want)


def test_a_non_finite_uav_has_no_code_and_a_result_without_flags_reads_the_strings():
    res = _random_fleets("paper-three", 4, 1)
    want = reason_codes(res.per_uav_reason)
    np.testing.assert_array_equal(uav_reason_codes(dataclasses.replace(res, violated={})), want)
    clear = {c: np.zeros_like(v) for c, v in res.violated.items()}
    feasible = np.ones_like(res.per_uav_feasible)
    feasible[0, 1] = False  # no category violated, not feasible: the "non-finite" UAV
    reason = np.full_like(res.per_uav_reason, "")
    reason[0, 1] = "non-finite"
    bad = dataclasses.replace(res, violated=clear, per_uav_feasible=feasible, per_uav_reason=reason)
    with pytest.raises(ValueError, match="non-finite"):
        uav_reason_codes(bad)
