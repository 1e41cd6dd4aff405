"""The compiled assembly (uavplan_env._assembly) gives the numpy assembly's CostResult to the bit.

``PathCost.assemble`` turns raw per-UAV quantities into terms, penalties and verdicts; its numpy
code (the ``numpy`` backend) is the definition, and the ``numba`` backend runs one compiled pass
instead. Both are run on the same RawTerms and every field of the two results is compared: floats
by their bits (inf and -0.0 included; a NaN need only be a NaN: its sign follows which operand of
an addition the compiler puts first, which IEEE 754 and LLVM leave open), bools and reason strings by value, with dtypes and shapes,
and the dicts key by key in order. Inputs: every built-in scenario's random and straight fleets
(raw from both backends, with and without inactive UAVs, finite and strict penalties), random
RawTerms by hypothesis (0 to 5 fleets of 1 to 130 UAVs, inf/nan/-0 values), and numpy's
summation order itself (:func:`uavplan_env._assembly.pairwise_sum`).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import uavplan_env as ue
from uavplan_env.cost import CostResult, RawTerms
from uavplan_env.terms import PATH_CATEGORIES

pytest.importorskip("numba")
pytestmark = pytest.mark.skipif(not ue.cost.numba_available(), reason="numba kernels off (UAVPLAN_NO_NUMBA)")
from uavplan_env import _assembly, _kernels  # noqa: E402


def _same(got: Any, want: Any, where: str) -> None:
    if isinstance(want, dict):
        assert list(got) == list(want), where
        for k in want:
            _same(got[k], want[k], f"{where}[{k!r}]")
        return
    if want is None:
        assert got is None, where
        return
    assert isinstance(got, np.ndarray) and got.dtype == want.dtype and got.shape == want.shape, (
        where,
        getattr(got, "dtype", type(got)),
        want.dtype,
        getattr(got, "shape", None),
        want.shape,
    )
    if want.dtype.kind == "f":  # the bits; a NaN is a NaN (IEEE 754 leaves its sign to the operand order)
        bits = f"i{want.itemsize}"
        bad = (got.view(bits) != want.view(bits)) & ~(np.isnan(got) & np.isnan(want))
        assert not bad.any(), (where, got[bad][:5], want[bad][:5])
    else:
        assert np.array_equal(got, want), where


def assert_same_result(got: CostResult, want: CostResult) -> None:
    """Every field of two CostResults equal to the bit (floats), by value (the rest)."""
    for f in fields(CostResult):
        _same(getattr(got, f.name), getattr(want, f.name), f.name)


def _pair(sc: Any) -> tuple[ue.PathCost, ue.PathCost]:
    return ue.PathCost(sc, backend="numba"), ue.PathCost(sc, backend="numpy")


def _waypoints(sc: Any, pop: int, rng: np.random.Generator) -> np.ndarray:
    """Random waypoints over the map box (most paths violate something) and two straight fleets."""
    W = rng.uniform(sc.box[:, 0], sc.box[:, 1], size=(pop, sc.n_uav, sc.n_waypoints, 3))
    t = np.linspace(0.0, 1.0, sc.n_waypoints + 2)[1:-1, None]
    W[: min(2, pop)] = sc.starts[:, None] + t * (sc.goals - sc.starts)[:, None]
    return W


@pytest.mark.parametrize("name", ue.list_scenarios())
@pytest.mark.parametrize("mode", ["finite", "strict"])
def test_builtins_assemble_to_the_bit(name: str, mode: str) -> None:
    sc = ue.load_scenario(name)
    if mode == "strict":
        sc = sc.replace(penalty_mode="strict")
    fast, ref = _pair(sc)
    rng = np.random.default_rng(28)
    C = fast.control_points(_waypoints(sc, 10, rng))
    active = rng.random((10, sc.n_uav)) < 0.6
    active[:, 0] = True  # at least one UAV per fleet
    seen: set[str] = set()
    for mask in (None, active) if sc.n_uav > 1 else (None,):
        for raw, S in (_kernels.raw_numba(fast.compiled, C, mask), ue.cost.raw_numpy(fast.compiled, C, mask)):
            got, want = fast.assemble(raw, S), ref.assemble(raw, S)
            assert_same_result(got, want)
            assert got.samples is S
            seen |= set(want.per_uav_reason.ravel())
    assert len(seen) >= 3  # several verdicts assembled
    # the whole call: control points, the kernel, the compiled assembly
    W = _waypoints(sc, 3, rng)
    raw, S = _kernels.raw_numba(fast.compiled, fast.control_points(W))
    assert_same_result(fast(W, return_samples=True), ref.assemble(raw, S))


def _raw(P: int, U: int, rng: np.random.Generator, special: float) -> RawTerms:
    """Random RawTerms: non-negative values, a ``special`` share of them inf, nan or -0.0."""
    nc = len(PATH_CATEGORIES)

    def values(*shape: int) -> np.ndarray:
        x = rng.exponential(1.0, shape) * 10.0 ** rng.integers(-3, 4, shape)
        odd = rng.random(shape) < special
        x[odd] = rng.choice([np.inf, np.nan, -0.0, 0.0], odd.sum())
        return x

    return RawTerms(
        values(P, U),
        values(P, U),
        values(P, U),
        rng.random((P, U, nc)) < 0.3,
        values(P, U, nc),
        rng.random((P, U, U)) < 0.3,
        values(P, U, U),
        values(P, U),
        values(P, U),
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    P=st.sampled_from([0, 1, 2, 5]),
    U=st.sampled_from([1, 2, 3, 7, 8, 9, 17, 130]),
    strict=st.booleans(),
    special=st.sampled_from([0.0, 0.05, 0.3]),
    weights=st.sampled_from([(0.5, 0.3, 0.2), (0.999, 0.0, 1e-3), (0.1, 0.2, 0.7)]),
    seed=st.integers(0, 2**32 - 1),
)
def test_random_raw_terms_assemble_to_the_bit(
    P: int, U: int, strict: bool, special: float, weights: tuple[float, float, float], seed: int
) -> None:
    rng = np.random.default_rng(seed)
    sc = ue.load_scenario("paper-single").replace(
        weights=weights, penalty_mode="strict" if strict else "finite", penalty=5e3, penalty_slope=7e2
    )
    fast, ref = _pair(sc)
    direct = rng.uniform(0.5, 200.0, U)
    for c in (fast, ref):  # the L0 of U UAVs (assemble reads nothing else of the fleet)
        c._direct = direct
    raw = _raw(P, U, rng, special)
    with np.errstate(all="ignore"):  # numpy warns of inf * 0 and the like; the compiled pass is silent
        want = ref.assemble(raw)
    assert_same_result(fast.assemble(raw), want)


def test_inactive_uavs_and_empty_or_single_populations() -> None:
    sc = ue.load_scenario("paper-three")
    fast, ref = _pair(sc)
    rng = np.random.default_rng(3)
    for pop, active in (
        (0, None),
        (1, None),
        (1, np.array([[False, True, False]])),
        (6, np.array([True, False, True])),
    ):
        W = _waypoints(sc, pop, rng)
        mask = None if active is None else np.array(np.broadcast_to(active, (pop, sc.n_uav)))
        raw, _ = _kernels.raw_numba(fast.compiled, fast.control_points(W), mask)
        got = fast(W, active=active)
        assert_same_result(got, ref.assemble(raw))
        assert len(got) == pop
        if active is not None:
            off = ~mask
            assert (got.per_uav_total[off] == 0).all() and (got.per_uav_reason[off] == "").all()


def test_any_layout_of_the_raw_arrays_is_one_signature_and_the_same_bits() -> None:
    sc = ue.load_scenario("paper-three")
    fast, ref = _pair(sc)
    raw, _ = _kernels.raw_numba(fast.compiled, fast.control_points(_waypoints(sc, 8, np.random.default_rng(4))))
    want = ref.assemble(raw)
    fast.assemble(raw)
    n = len(_assembly.assemble_numba.signatures)
    odd = RawTerms(**{f.name: getattr(raw, f.name) for f in fields(RawTerms)})
    odd.length = np.asfortranarray(np.repeat(raw.length, 2, axis=0)[::2])  # strided
    odd.depth = raw.depth.copy()
    odd.depth.flags.writeable = False  # read-only
    assert_same_result(fast.assemble(odd), want)
    assert len(_assembly.assemble_numba.signatures) == n
    # a field of another dtype than RawTerms names takes the numpy code
    odd.length = raw.length.astype(np.float32)
    assert_same_result(fast.assemble(odd), ref.assemble(odd))


def test_non_finite_totals_are_never_feasible() -> None:
    sc = ue.load_scenario("paper-three")
    fast, ref = _pair(sc)
    raw, _ = _kernels.raw_numba(fast.compiled, fast.control_points(_waypoints(sc, 4, np.random.default_rng(5))))
    raw.viol[:] = False
    raw.pair_viol[:] = False
    raw.length[0, 1] = np.nan
    raw.height[1, 0] = np.inf
    got = fast.assemble(raw)
    assert_same_result(got, ref.assemble(raw))
    assert list(got.reason[:2]) == ["non-finite", "non-finite"] and not got.feasible[:2].any()
    assert got.per_uav_reason[0, 1] == "non-finite" and got.per_uav_reason[0, 0] == ""


@pytest.mark.parametrize("n", [*range(0, 40), 127, 128, 129, 255, 256, 257, 300, 1000, 1024, 1031])
def test_pairwise_sum_is_numpys_summation(n: int) -> None:
    rng = np.random.default_rng(n)
    a = (rng.standard_normal((3, n)) * 10.0 ** rng.uniform(-6, 6, (3, n))).copy()
    want = a.sum(axis=1)
    out = np.empty(3)
    _assembly.row_sums(a, 3, n, out)
    assert out.view(np.int64).tolist() == want.view(np.int64).tolist()
