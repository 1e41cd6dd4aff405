"""The cost backends behind one contract (issue 20).

* One backend rule: ``uavplan_env/_backend.py`` and ``optimizers/_backend.py`` are the same file
  (neither package may import the other), and every ``backend=`` owner (PathCost, World, the
  SCHO family) selects by it.
* The numba kernel's stages (:mod:`uavplan_env._kernels`) are the twins of the numpy reference's
  functions of the same names (:mod:`uavplan_env.cost`), tested here stage by stage: each kernel
  stage gets the reference's own input for one path (or fleet) and must give the reference's
  output for it.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env import _backend, cost

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ["paper-single", "paper-three", "dense-threats", "crossing-fleet", "hetero-three", "city-fleet"]


# ---------------------------------------------------------------------- one backend rule
def test_the_two_packages_share_one_backend_rule() -> None:
    assert (ROOT / "uavplan_env" / "_backend.py").read_bytes() == (ROOT / "optimizers" / "_backend.py").read_bytes()


def _owners_select(backend: str) -> dict[str, str]:
    from optimizers.scho import resolve_backend

    return {
        "rule": _backend.select_backend("x", backend),
        "PathCost": ue.PathCost("paper-single", backend=backend).backend,
        "World": ue.World("paper-single", backend=backend).backend,
        "scho": "numpy" if resolve_backend("scho", backend) is None else "numba",
    }


@pytest.mark.parametrize("no_numba", ["", "1"])
def test_every_owner_selects_by_the_rule(no_numba: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("UAVPLAN_NO_NUMBA", no_numba)
    installed = importlib.util.find_spec("numba") is not None
    want_auto = "numba" if installed and not no_numba else "numpy"
    assert set(_owners_select("auto").values()) == {want_auto}
    assert set(_owners_select("numpy").values()) == {"numpy"}
    if installed:  # an explicit request is honoured whatever UAVPLAN_NO_NUMBA says
        assert set(_owners_select("numba").values()) == {"numba"}


def test_bad_or_unavailable_backend_is_one_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    for make in (lambda b: ue.PathCost("paper-single", backend=b), lambda b: ue.World("paper-single", backend=b)):
        with pytest.raises(ValueError, match=r"backend must be 'auto', 'numba' or 'numpy', got 'gpu'"):
            make("gpu")
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "numba" else real(name, *a))
    with pytest.raises(ValueError, match="PathCost: backend 'numba' requested but numba is not installed"):
        ue.PathCost("paper-single", backend="numba")
    assert _backend.select_backend("x", "auto") == "numpy"


# ---------------------------------------------------------------------- the kernel stage by stage
@pytest.fixture(scope="module")
def kernels() -> Any:
    pytest.importorskip("numba")
    from uavplan_env import _kernels

    return _kernels


def _population(name: str, pop: int = 12) -> tuple[Any, np.ndarray]:
    """A PathCost and control points (pop, n_uav, n_control, 3): random waypoints over the map box
    (most paths violate something, so every check is exercised) and a few straight fleets."""
    sc = ue.load_scenario(name)
    pc = ue.PathCost(sc, backend="numpy")
    rng = np.random.default_rng(20)
    W = rng.uniform(sc.box[:, 0], sc.box[:, 1], size=(pop, sc.n_uav, sc.n_waypoints, 3))
    t = np.linspace(0.0, 1.0, sc.n_waypoints + 2)[1:-1, None]
    W[:2] = sc.starts[:, None] + t * (sc.goals - sc.starts)[:, None]  # straight lines
    return pc, pc.control_points(W)


@pytest.mark.parametrize("name", SCENARIOS)
def test_kernel_stages_match_the_reference_functions(name: str, kernels: Any) -> None:
    pc, C = _population(name)
    cs = pc.compiled
    P, U = C.shape[:2]
    n = cs.n_samples
    span = float(np.ptp(pc.scenario.box, axis=1).max())
    consts, pinv, bounds, frame, _ = kernels.kernel_tables(cs, kernels.BOUND_AFTER_SAMPLES)

    # arc_length_samples: control points -> samples
    S = cost.arc_length_samples(cs, C)
    work = kernels.arc_work(cs.dense_weights, n)  # its arrays, each passed on its own
    for p in range(P):
        for u in range(U):
            Su = np.empty((n, 3))
            kernels.arc_length_samples(C[p, u], cs.dense_first, cs.dense_spans, *work, Su)
            np.testing.assert_allclose(Su, S[p, u], rtol=0, atol=1e-9 * span)

    # the per-path stages, each on the reference's samples
    height, terrain, box = cost.sample_terms(cs, S)
    length, radar, nofly, climb = cost.segment_terms(cs, S)
    building = cost.building_terms(cs, S)
    curve, turn = cost.turn_terms(cs, S)
    nb = cs.bldg_box.shape[0]
    scratch_b = (
        np.empty(cs.bldg_max_edges + 2),
        np.empty(nb, np.int64),
        np.empty(nb),
        np.empty(nb, np.int64),
    )
    seg = np.empty((P, U, n - 1))
    scratch_t = (np.empty(n, np.int64), *(np.empty(n + 3) for _ in range(4)))
    scratch_s = kernels.seg_work(n)
    for p in range(P):
        for u in range(U):
            got = kernels.sample_terms(S[p, u], *kernels.terrain_args(cs), consts, pinv, bounds, frame, *scratch_t)
            want = (height, *terrain, *box)
            for g, w in zip(got, want, strict=True):
                np.testing.assert_allclose(g, w[p, u], rtol=1e-10, atol=1e-12)
            got = kernels.segment_terms(
                S[p, u], cs.radars, cs.nofly, cs.tan_climb_max[u], cs.climb_max[u], cs.leg_eps, seg[p, u],
                *scratch_s[:10], *scratch_s[12:],
            )  # fmt: skip
            want = (length, *radar, *nofly, *climb)
            for g, w in zip(got, want, strict=True):
                np.testing.assert_allclose(g, w[p, u], rtol=1e-10, atol=1e-12)
            np.testing.assert_allclose(seg[p, u], np.linalg.norm(np.diff(S[p, u], axis=0), axis=-1), rtol=1e-14)
            got = kernels.building_terms(S[p, u], *kernels.building_args(cs), *scratch_b)
            assert got[0] == building[0][p, u]
            np.testing.assert_allclose(got[1], building[1][p, u], rtol=1e-10, atol=1e-12)
            got = kernels.turn_terms(
                seg[p, u], cs.cos_theta_max[u], cs.theta_max[u], cs.leg_eps, *scratch_s[3:6], *scratch_s[10:12]
            )
            # the largest angle is acos(min cos): near a straight line one ulp of the cosine
            # (1.1e-16) moves it by sqrt(2.2e-16) ~ 1.5e-8 rad, hence its looser tolerance
            for g, w, tol in zip(got, (curve, *turn), (1e-12, 0, 1e-12, 1e-7), strict=True):
                np.testing.assert_allclose(g, w[p, u], rtol=1e-10, atol=tol)

    # the per-fleet stages: the shared clock, then the pairs
    if U < 2:
        return
    pos = cost.clock_positions(cs, S)
    pair_viol, pair_depth = cost.separation_terms(cs, pos)
    act = np.ones(U, dtype=bool)
    tj = np.arange(n) / (n - 1)
    for p in range(P):
        kpos = np.empty(3 * U * n)  # one block per axis: (3, U, n) flattened
        kernels.clock_positions(S[p], length[p], seg[p], cs.synchronous, cs.speed_ratio, act, tj, kpos)
        np.testing.assert_allclose(np.moveaxis(kpos.reshape(3, U, n), 0, -1), pos[p], rtol=0, atol=1e-9 * span)
        pv = np.zeros((U, U), dtype=bool)
        pd = np.zeros((U, U))
        flags = np.empty(n, dtype=np.int64)
        kernels.separation_terms(np.moveaxis(pos[p], -1, 0).ravel(), cs.safe_separation, act, pv, pd, flags)
        np.testing.assert_array_equal(pv, pair_viol[p])
        np.testing.assert_allclose(pd, pair_depth[p], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_stages_compose_to_the_backends(name: str, kernels: Any) -> None:
    # raw_from_samples is its stages; the fused kernel is its stages: both give one RawTerms
    pc, C = _population(name)
    want, S = cost.raw_numpy(pc.compiled, C)
    got, Sk = kernels.raw_numba(pc.compiled, C)
    assert isinstance(got, cost.RawTerms) and isinstance(want, cost.RawTerms)
    np.testing.assert_allclose(Sk, S, rtol=0, atol=1e-9 * float(np.ptp(pc.scenario.box, axis=1).max()))
    for k in ("viol", "pair_viol"):
        np.testing.assert_array_equal(getattr(got, k), getattr(want, k))
    for k in ("length", "height", "curve", "depth", "pair_depth", "max_climb"):
        np.testing.assert_allclose(getattr(got, k), getattr(want, k), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got.max_turn, want.max_turn, rtol=1e-9, atol=1e-7)  # acos near 1 (above)
    # the population exercises the checks: several categories both violated and clear in it
    mixed = want.viol.any(axis=(0, 1)) & ~want.viol.all(axis=(0, 1))
    assert mixed.sum() >= 2
