"""Pinned costs: the built-ins' costs on fixed random fleets, stored to the bit.

``tests/data/cost_pinned.json`` holds, for each of the four original built-ins, 16 seeded fleets
scored by both backends under both timings (per-UAV totals as exact float reprs, and reasons). It
was written at commit 8f7f541, before per-UAV speeds and limits and the ``active`` mask existed,
by this module: ``.venv/bin/python tests/test_cost_pinned.py --write``. A scenario without per-UAV
settings must still cost exactly that: the numpy reference to the bit, and the numba kernel with the
same reasons and totals within ``NUMBA_RTOL`` of its pinned ones.

Why the kernel has a tolerance (issue 28): two of its SIMD-friendly forms round differently from
the reference. Its terrain evaluates the peaks' ``exp(-e)`` by its own branch-free polynomial
(``_kernels.exp_neg``, which LLVM vectorises; libm's ``exp`` is a call it cannot), within 1 ulp of
the exact value as libm's is, but not always the same ulp (tests/test_kernel_math.py): a height of
up to 10 peaks moves by a few ulps; so do the analytic baseline's sines and cosines and the climb
depths' arc tangents (``_kernels.sincos``, ``_kernels.atan_pos``, also within 1 ulp). And a path's length, which places the arc-length samples, is
summed in 4 running sums instead of one, and its running length by groups of 4 chords: they move
by a few ulps too, and every sample with them, by about 1e-14 of the map. The largest change of a
total on these fleets: 7.5e-15 of itself (1.2e-14 before the grouped running length; the same with
``sincos`` and ``atan_pos``);
``NUMBA_RTOL`` = 1e-12 is about a hundred times that. The verdicts are held exactly, here and on the fuzz corpus (tests/test_fuzz.py).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import uavplan_env as ue

PINNED = Path(__file__).resolve().parent / "data" / "cost_pinned.json"
NAMES = ("paper-single", "paper-three", "dense-threats", "crossing-fleet")
TIMINGS = ("constant-speed", "synchronous")
#: Relative tolerance of the numba kernel's totals against the pinned ones (module docstring).
NUMBA_RTOL = 1e-12


def _fleets(sc: ue.Scenario) -> np.ndarray:
    """16 fleets (16, n_uav, n_waypoints, 3): 8 random over the map, 8 near the straight lines."""
    rng = np.random.default_rng(2026)
    W = rng.uniform(sc.box[:, 0], sc.box[:, 1], (16, sc.n_uav, sc.n_waypoints, 3))
    t = np.linspace(0.0, 1.0, sc.n_waypoints + 2)[1:-1, None]
    W[8:] = sc.starts[:, None] + t * (sc.goals - sc.starts)[:, None] + rng.normal(0.0, 2.0, (8, sc.n_uav, 1, 3))
    return W


def _outputs(name: str, timing: str, backend: str) -> dict[str, Any]:
    sc = ue.load_scenario(name)
    res = ue.PathCost(sc.replace(timing=timing), backend=backend)(_fleets(sc))
    return {
        "per_uav_total": [[repr(float(v)) for v in row] for row in res.per_uav_total],
        "per_uav_reason": res.per_uav_reason.tolist(),
    }


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("name", NAMES)
def test_costs_equal_the_pinned_values(name: str, backend: str) -> None:
    if backend == "numba":
        pytest.importorskip("numba")
    pinned = json.loads(PINNED.read_text())
    for timing in TIMINGS:
        want = pinned[f"{name}|{timing}|{backend}"]
        got = _outputs(name, timing, backend)
        assert got["per_uav_reason"] == want["per_uav_reason"]
        if backend == "numpy":
            assert got["per_uav_total"] == want["per_uav_total"], f"{name} {timing} {backend}"
        else:
            np.testing.assert_allclose(
                np.array(got["per_uav_total"], dtype=float),
                np.array(want["per_uav_total"], dtype=float),
                rtol=NUMBA_RTOL,
                atol=0.0,
                err_msg=f"{name} {timing} {backend}",
            )


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    doc = {f"{n}|{t}|{b}": _outputs(n, t, b) for n in NAMES for t in TIMINGS for b in ("numpy", "numba")}
    PINNED.parent.mkdir(exist_ok=True)
    PINNED.write_text(json.dumps(doc, indent=0) + "\n")
    print(f"wrote {PINNED} ({len(doc)} entries)")
