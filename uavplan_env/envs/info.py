"""Step infos that every client can stack: flat numeric keys, plus an optional rich layer.

Default (``info="flat"``), every step, every env (per agent in the fleet env):

=====================  =======  ==============================================================
key                    type     meaning
=====================  =======  ==============================================================
``cost``               float    total cost of the completed path (fleet env: the agent's share)
``cost_<term>``        float    each term of :data:`uavplan_env.TERMS` (before weights), e.g.
                                ``cost_path``, ``cost_threat``, ``cost_collision``
``feasible``           bool     the path's (fleet env: the fleet's) verdict
``reason_code``        int      the violated categories as a bit mask (table below); 0 = none
``is_success``         bool     True on the last step of a feasible path (SB3 reads it)
``step``               int      waypoints placed so far
``waypoints``          float    ``(K, 3)`` world units: the completed path ``cost`` scores (on
                                the last step: the flown path)
=====================  =======  ==============================================================

The fleet env adds ``fleet_cost`` (float), ``uav_feasible`` (bool) and ``uav_reason_code``
(int): the agent's own path's verdict.

``reason_code`` is ``sum(2**i for each violated CATEGORIES[i])``, derived from
:data:`uavplan_env.CATEGORIES` (so a new category gets the next bit), the same bit layout as the
cost model's reason strings: :func:`reason_string` turns a code back into the ``"+"``-joined
string (:func:`reason_table` lists them all): bit ``i`` is ``CATEGORIES[i]``, so ``1`` is the
first category, ``2`` the second, ``3`` both; ``python -c "from uavplan_env.envs.info import
reason_table; print(reason_table())"`` prints the table of the installed version.

``info="rich"`` adds ``cost_terms`` (a dict term -> float) and ``reason`` (the string, ``""``
when feasible; fleet env also ``uav_reason``): readable, but a nested dict and a string do not
stack in vectorised clients such as TorchRL's ``GymEnv(id, num_envs=N)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan_env.cost import CATEGORIES, TERMS

if TYPE_CHECKING:
    from uavplan_env.cost import CostResult

__all__ = ["TERM_KEYS", "cost_info", "reason_code", "reason_codes", "reason_string", "reason_table", "uav_reason_codes"]

#: the flat info key of each cost term
TERM_KEYS = {t: f"cost_{t}" for t in TERMS}


def reason_table() -> dict[int, str]:
    """Every ``reason_code`` and its reason string (``0: ""``), derived from ``CATEGORIES``."""
    return {m: "+".join(c for b, c in enumerate(CATEGORIES) if m >> b & 1) for m in range(1 << len(CATEGORIES))}


_NAMES = np.array(list(reason_table().values()))
_CODES = {name: code for code, name in reason_table().items()}
_ORDER = np.argsort(_NAMES, kind="stable")
_SORTED = _NAMES[_ORDER]
_BIT_VALUES = np.left_shift(1, np.arange(len(CATEGORIES), dtype=np.int64))  # category i -> 2**i


def reason_codes(reasons: Any) -> np.ndarray:
    """``reason_code`` (int64, same shape) of an array of reason strings, vectorised."""
    r = np.asarray(reasons, dtype=str)
    flat = r.reshape(-1)
    idx = np.minimum(np.searchsorted(_SORTED, flat), _SORTED.size - 1)
    bad = _SORTED[idx] != flat
    if bad.any():
        raise ValueError(f"unknown reason {str(flat[bad][0])!r}: not a '+'-join of {CATEGORIES}")
    return _ORDER[idx].astype(np.int64).reshape(r.shape)


def uav_reason_codes(res: CostResult) -> np.ndarray:
    """``reason_codes(res.per_uav_reason)`` (int64 ``(pop, n_uav)``) read from the cost's violation
    flags ``res.violated`` (the bits the reason strings were made of) instead of parsed back from
    the strings: the same codes, without a string search per UAV per step. A UAV whose reason is
    "non-finite" (no category violated, a non-finite cost) has no code: the ValueError of
    :func:`reason_codes`, as before."""
    violated = res.violated
    if set(violated) != set(CATEGORIES):  # a result without the flags: the strings
        return reason_codes(res.per_uav_reason)
    # one (pop, n_uav, n_categories) stack dotted with the bit values: a few numpy calls instead
    # of three per category (the sum of distinct powers of two is the bitwise or, exactly)
    flags = np.stack([np.asarray(violated[c], dtype=np.bool_) for c in CATEGORIES], axis=-1)
    code = flags.astype(np.int64) @ _BIT_VALUES
    if ((code == 0) & ~np.asarray(res.per_uav_feasible, dtype=np.bool_)).any():
        return reason_codes(res.per_uav_reason)  # raises on the "non-finite" reason
    return code


def reason_code(reason: str) -> int:
    """The ``reason_code`` of one reason string (``""`` -> 0)."""
    try:
        return _CODES[reason]
    except KeyError:
        raise ValueError(f"unknown reason {reason!r}: not a '+'-join of {CATEGORIES}") from None


def reason_string(code: int) -> str:
    """The ``"+"``-joined category string of a ``reason_code``."""
    code = int(code)
    if not 0 <= code < _NAMES.size:
        raise ValueError(f"reason_code must be in [0, {_NAMES.size - 1}], got {code}")
    return str(_NAMES[code])


def cost_info(res: CostResult, i: int, u: int | None = None, rich: bool = False) -> dict[str, Any]:
    """The cost entries of the info of copy ``i`` (and UAV ``u``: its share; or the whole path).

    Keys ``cost``, ``cost_<term>``, ``feasible``, ``reason_code`` (and, ``rich``, ``cost_terms``
    and ``reason``); the fleet verdict is ``res.feasible`` / ``res.reason`` either way. Fresh
    Python objects each call, so infos never share mutable data.
    """
    if u is None:
        total, terms = res.total[i], {t: res.terms[t][i] for t in TERMS}
    else:
        total, terms = res.per_uav_total[i, u], {t: res.per_uav_terms[t][i, u] for t in TERMS}
    reason = str(res.reason[i])
    out: dict[str, Any] = {"cost": float(total)}
    for t in TERMS:
        out[TERM_KEYS[t]] = float(terms[t])
    out["feasible"] = bool(res.feasible[i])
    out["reason_code"] = reason_code(reason)
    if rich:
        out["cost_terms"] = {t: float(terms[t]) for t in TERMS}
        out["reason"] = reason
    return out
