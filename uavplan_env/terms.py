"""The names the cost model reports, defined once: its terms and its violation categories.

``TERMS`` are the five terms of ``f = w1*path + w2*height + w3*curve + threat + collision``.
``CATEGORIES`` are the constraint categories a verdict can name (``reason`` strings join the
violated ones with "+", in this order). ``CATEGORY_TERM`` says which term carries each
category's penalty. The integer codes (``TERRAIN`` ... ``SEPARATION``) index the per-path
violation arrays of both cost backends (numba reads them as compile-time constants).
"""

from __future__ import annotations

__all__ = [
    "BUILDING",
    "CATEGORIES",
    "CATEGORY_TERM",
    "CLIMB",
    "NOFLY",
    "NON_FINITE",
    "OUT_OF_MAP",
    "PATH_CATEGORIES",
    "RADAR",
    "SEPARATION",
    "TERMS",
    "TERRAIN",
    "THREAT_CATEGORIES",
    "TURN",
]

TERMS = ("path", "height", "curve", "threat", "collision")

#: Violation categories in reason strings, in this order ("+"-joined when several apply).
CATEGORIES = ("terrain", "radar", "no-fly", "building", "out-of-map", "turn", "climb", "separation")
#: Integer code of each category (its index in CATEGORIES).
TERRAIN, RADAR, NOFLY, BUILDING, OUT_OF_MAP, TURN, CLIMB, SEPARATION = range(len(CATEGORIES))
#: Categories checked on one path alone (the backends' per-path columns); separation needs a pair.
PATH_CATEGORIES = CATEGORIES[:SEPARATION]
#: The term that carries each category's penalty: obstacles in J_o, the flight limits (turn rate,
#: climb angle) in J_curve (divided by w3, so the weighted total carries the plain constant),
#: separation in J_m.
CATEGORY_TERM = {
    "terrain": "threat",
    "radar": "threat",
    "no-fly": "threat",
    "building": "threat",
    "out-of-map": "threat",
    "turn": "curve",
    "climb": "curve",
    "separation": "collision",
}
THREAT_CATEGORIES = tuple(c for c in CATEGORIES if CATEGORY_TERM[c] == "threat")
#: The reason of a fleet whose cost is not finite although no constraint is violated (an input
#: beyond what the model can represent): such a fleet is never feasible.
NON_FINITE = "non-finite"
