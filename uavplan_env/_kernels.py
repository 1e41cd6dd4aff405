"""Numba kernels behind ``PathCost(backend="numba")``: one fused pass per fleet.

Compiled lazily on the first cost evaluation (never at import) with ``cache=True``, so the
compile (a few seconds) is paid once per machine, not per process. The kernel computes exactly
what :func:`uavplan_env.cost.raw_numpy` computes (the numpy/scipy reference, cross-checked in
tests/test_cost.py) from the control points: the dense spline (banded basis), its cumulative
length, the arc-length samples (interpolated along the dense polyline), then every term
and check with the loops fused so that no (pop, n_samples, n_threats) temporaries are built, plus
cheap bounding-box prefilters before each exact segment test. The per-fleet function is a chain of
stages named after the reference's functions (``arc_length_samples``, ``sample_terms``,
``segment_terms``, ``turn_terms``, ``clock_positions``, ``separation_terms``), each inlined into
the fused pass and tested against its twin (tests/test_cost_backends.py). The drivers read the
scenario as one :class:`~uavplan_env.world.compiled.CompiledScenario` argument and pass each stage
the arrays it reads one by one (:func:`_fleet_range`: reference counts); violations are indexed by
the codes of :mod:`uavplan_env.terms`.

Two drivers share one loop over fleets (:func:`_fleet_range`): ``fleet_serial`` (small populations, e.g. an RL env
scoring one fleet) and ``fleet_parallel`` (``prange`` over chunks of fleets, ``CHUNKS_PER_THREAD``
per thread, numba's fork-safe workqueue threading layer, calls serialised by a lock). Each chunk
allocates its work arrays once (:func:`fleet_work`), never per fleet or path. Both read the
per-scenario tables of :func:`kernel_tables`, built once and cached.

The dense spline reads its basis weights and writes the polyline's axes as separate 1-D arrays
(:func:`arc_work`; the same bits as rows of one 2-D scratch array, tests/test_cost_pinned.py).

Shortcuts that skip work whose result is known without doing it (every output bit-identical with
and without them: ``raw_numba(..., prefilter=False)``, tests/test_kernel_prefilters.py): the
terrain bound table (:func:`terrain_bounds`: a sample provably more than ``min_clearance`` above
the ground adds nothing to the terrain terms, so its height is not computed), the baseline cap
(:func:`baseline_cap`: under ``combine = "max"`` a peak sum at or above it is the height) and the
separation prefilter (:func:`separation_terms`: a tick interval over which a pair stays apart on
one axis needs no closest-approach test) and the building grid (:func:`seg_buildings`: a segment
visits only the buildings listed in the grid cells its box touches, and box-tests them before the
exact test; ``prefilter=False`` puts every building in one cell). The terrain bound table bounds the
ground alone, which is all the terrain check reads: buildings are their own category, tested
exactly by their own stage (:func:`building_terms`), never through the terrain height.

SIMD (issue 28): the loops that hold most of a path's arithmetic are written without calls or
branches so that LLVM runs them 4 doubles at a time (AVX2): the dense spline and its chords, the
peaks' ``exp(-e)`` and the analytic baseline's sines and cosines over the samples the bound
table does not clear (:func:`exp_neg`, :func:`sincos`, :func:`sample_terms`), the climb depths'
arc tangents (:func:`atan_pos`, :func:`segment_terms`), and each radar and no-fly zone over all intervals of a path
(:func:`radar_zones`, :func:`nofly_zones`, their prefilters as masks, :func:`zone_near`), and the
separation prefilter over each pair's tick intervals (:func:`separation_terms`). Two
dependency chains are cut short instead (:func:`arc_length_samples`; numba runs LLVM without its
SLP vectoriser, so these stay scalar): a path's length is summed in 4 running sums, and its running
length advances by one group of 4 chords per dependent addition. Two rules make SIMD happen. An
array index that numba cannot prove non-negative (a loop from a start read from memory) gets a
wraparound select per access, which turns vector loads and stores into scalar gathers: such loops
index by ``np.uint64`` (the dense spline's loop ran 4.7x slower without it). And data-dependent
branches that random paths mispredict are replaced by selects and by writes at a running count
(each sample's chord, the steep intervals of the climb test). Other sums keep the reference's
order, so the changes of rounding are those of the kernel's own ``exp``, ``sin``, ``cos`` and
``atan``, the length's and the running length's.

The approximations: a Gaussian peak whose exponent exceeds ``PEAK_CUTOFF`` (= 36) is skipped,
changing the terrain height by less than ``h * exp(-36)`` (about 2.3e-14 for h = 100, one ulp of
100); ``exp_neg``, ``sincos`` and ``atan_pos`` are within 1 ulp of libm's ``exp``, ``sin``,
``cos`` and ``atan`` (libm's are within 1 ulp of the exact values too, not always on the same side:
tests/test_kernel_math.py), so heights and climb depths may differ from the reference by a few ulps
and the length and the running length by a few ulps, moving the samples by about 1e-14 of the map
(tests/test_cost_pinned.py states the tolerance of the totals; verdicts are held exactly).
"""

from __future__ import annotations

import math
import os
import threading
from typing import TYPE_CHECKING

import numba
import numpy as np
from numba import njit, prange, types
from numba.extending import intrinsic

from uavplan_env.cost.raw import RawTerms
from uavplan_env.terms import BUILDING, CLIMB, NOFLY, OUT_OF_MAP, RADAR, TERRAIN, TURN
from uavplan_env.world.compiled import building_grid

if TYPE_CHECKING:
    from uavplan_env.world.compiled import CompiledScenario

# Fork safety: the default GNU OpenMP layer aborts a forked child ("fork() called from a process
# already using GNU OpenMP"), and multiprocessing forks on Linux. The workqueue layer is
# fork-safe but not thread-safe, hence the lock. A layer chosen by the user
# (NUMBA_THREADING_LAYER) is respected.
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "workqueue"  # type: ignore[attr-defined]  # numba.config fills itself at import
_PARALLEL_LOCK = threading.Lock()

PEAK_CUTOFF = 36.0
#: Populations with at least this many paths (pop * n_uav) use the multi-threaded kernel.
PARALLEL_MIN_PATHS = 256
#: ``(consts, pinv, bounds, frame, shortcuts)``: what the drivers read besides the CompiledScenario
#: (:func:`kernel_tables`).
Tables = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]


@intrinsic
def _f64_from_bits(typingctx, bits):  # type: ignore[no-untyped-def]  # numba's intrinsic protocol
    """The float64 whose IEEE-754 bits are the int64 ``bits`` (a bit cast: LLVM vectorises it)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return builder.bitcast(args[0], context.get_value_type(types.float64))

    return sig, codegen


@intrinsic
def _bits_from_f64(typingctx, x):  # type: ignore[no-untyped-def]  # numba's intrinsic protocol
    """The int64 holding the IEEE-754 bits of the float64 ``x`` (a bit cast: LLVM vectorises it)."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return builder.bitcast(args[0], context.get_value_type(types.int64))

    return sig, codegen


# exp(-e) = 2^-k exp(r), r = k ln 2 - e in [-ln2/2, ln2/2]: Cody-Waite reduction with fdlibm's split
# of ln 2 (k ln2_hi is exact for k < 2^11), then the Taylor polynomial of exp to degree 13 (its
# remainder |r|^14 / 14! < 5e-18 on that interval, below half an ulp of 1)
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10


@njit(cache=True, inline="always")
def exp_neg(e: float) -> float:
    """``exp(-e)`` for ``0 <= e <= PEAK_CUTOFF``, within 1 ulp of the exact value (as is libm's
    ``exp``; the two differ by at most 1 ulp, tests/test_kernel_math.py), and unlike a libm call
    vectorisable: no call, no branch, no table (the power of two is built from its bits), so a loop
    of them over peaks or samples runs 4 at a time on AVX2."""
    k = np.floor(e * _LOG2E + 0.5)
    r = (k * _LN2_HI - e) + k * _LN2_LO
    p = 1.0 / 6227020800.0
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    two_k: float = _f64_from_bits((1023 - np.int64(k)) << 52)  # type: ignore[call-arg]  # an intrinsic, called compiled
    return p * two_k  # 2^-k, 0 <= k <= 52


# sin and cos: fdlibm's (FreeBSD msun) medium-size argument reduction x = n pi/2 + (y0 + y1), pi/2
# in three 33-bit parts with their tails (e_rem_pio2.c), then its kernels on [-pi/4, pi/4]
# (k_sin.c, k_cos.c: errors below 1 ulp), for |x| < SINCOS_MAX; the quadrant picks by selects
_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_2T = 2.02226624879595063154e-21
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32
_TOINT = 6755399441055744.0  # 1.5 * 2^52: (v + _TOINT) - _TOINT rounds v to the nearest integer
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
#: :func:`sincos` holds for ``|x|`` below this (2^19 pi/2, inside fdlibm's medium range 2^20 pi/2);
#: beyond it, and for inf and NaN, its callers use libm.
SINCOS_MAX = 823549.6


@njit(cache=True, inline="always")
def sincos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` for ``|x| < SINCOS_MAX``, each within 1 ulp of the exact value (as libm's
    are; the two differ by at most 1 ulp, tests/test_kernel_math.py), and unlike a libm call
    vectorisable: no call, no branch, no table. Outside that range the result is not sin and cos."""
    fn = (x * _INVPIO2 + _TOINT) - _TOINT
    r = x - fn * _PIO2_1  # exact: fn has at most 20 bits, _PIO2_1 33
    # fdlibm's second round (good to 118 bits) always: where its first would do, the second only
    # adds accuracy; its third (151 bits) where the cancellation exceeds 49 bits, as fdlibm decides
    t = r
    w = fn * _PIO2_2
    r = t - w
    w = fn * _PIO2_2T - ((t - r) - w)
    y0 = r - w
    ex = (_bits_from_f64(x) >> 52) & 0x7FF  # type: ignore[call-arg]  # an intrinsic, called compiled
    ey = (_bits_from_f64(y0) >> 52) & 0x7FF
    t = r
    w3 = fn * _PIO2_3
    r3 = t - w3
    w3 = fn * _PIO2_3T - ((t - r3) - w3)
    deep = ex - ey > 49
    r = r3 if deep else r
    w = w3 if deep else w
    y0 = r - w
    y1 = (r - y0) - w
    z = y0 * y0
    zz = z * z
    v = z * y0
    sr = _S2 + z * (_S3 + z * _S4) + z * zz * (_S5 + z * _S6)
    ks = y0 - ((z * (0.5 * y1 - v * sr) - y1) - v * _S1)
    cr = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    cw = 1.0 - hz
    kc = cw + (((1.0 - cw) - hz) + (z * cr - y0 * y1))
    # quadrant n: an odd one swaps the two, n & 2 negates the sine, (n + 1) & 2 the cosine (as
    # factors +-1, exact; a chain of selects on n would keep LLVM from vectorising the loop)
    n = np.int64(fn)
    odd = (n & 1) == 1
    s = kc if odd else ks
    c = ks if odd else kc
    return s * (1.0 - (n & 2)), c * (1.0 - ((n + 1) & 2))


# atan: fdlibm's (FreeBSD msun s_atan.c) reduction of t >= 0 to one of five intervals (t itself, or
# (2t - 1) / (2 + t), (t - 1) / (t + 1), (t - 1.5) / (1 + 1.5 t), -1 / t with atan(1/2), atan(1),
# atan(3/2), pi/2 in two parts) and its polynomial; the interval picked by selects and one division
_ATANHI = (
    4.63647609000806093515e-01,
    7.85398163397448278999e-01,
    9.82793723247329054082e-01,
    1.57079632679489655800e00,
)
_ATANLO = (
    2.26987774529616870924e-17,
    3.06161699786838301793e-17,
    1.39033110312309984516e-17,
    6.12323399573676603587e-17,
)
_AT0 = 3.33333333333329318027e-01
_AT1 = -1.99999999998764832476e-01
_AT2 = 1.42857142725034663711e-01
_AT3 = -1.11111104054623557880e-01
_AT4 = 9.09088713343650656196e-02
_AT5 = -7.69187620504482999495e-02
_AT6 = 6.66107313738753120669e-02
_AT7 = -5.83357013379057348645e-02
_AT8 = 4.97687799461593236017e-02
_AT9 = -3.65315727442169155270e-02
_AT10 = 1.62858201153657823623e-02


@njit(cache=True, inline="always")
def atan_pos(t: float) -> float:
    """``atan(t)`` for ``t >= 0`` (``inf``: pi/2), within 1 ulp of libm's ``math.atan``
    (tests/test_kernel_math.py), and unlike a libm call vectorisable: no call, no branch, no table
    lookup by index (the interval's constants are chosen by selects)."""
    a = t < 0.4375
    b = t < 0.6875
    c = t < 1.1875
    d = t < 2.4375
    num = t if a else ((2.0 * t - 1.0) if b else ((t - 1.0) if c else ((t - 1.5) if d else -1.0)))
    den = 1.0 if a else ((2.0 + t) if b else ((t + 1.0) if c else ((1.0 + 1.5 * t) if d else t)))
    hi = 0.0 if a else (_ATANHI[0] if b else (_ATANHI[1] if c else (_ATANHI[2] if d else _ATANHI[3])))
    lo = 0.0 if a else (_ATANLO[0] if b else (_ATANLO[1] if c else (_ATANLO[2] if d else _ATANLO[3])))
    x = num / den  # t / 1.0 is t: the first interval is not reduced
    z = x * x
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    # fdlibm: x - x (s1 + s2) on the first interval, hi - ((x (s1 + s2) - lo) - x) on the others;
    # with hi = lo = 0 the second is the first to the bit (IEEE subtraction is antisymmetric)
    return hi - ((x * (s1 + s2) - lo) - x)


@njit(cache=True, inline="always")
def peak_term(x: float, y: float, peaks: np.ndarray, q: int) -> float:
    """Peak ``q``'s height at ``(x, y)`` (``peaks`` columns x_i, y_i, h_i, 1/xs_i, 1/ys_i), 0 where
    its exponent reaches ``PEAK_CUTOFF``; branch-free (a select), so loops over it vectorise."""
    u = (x - peaks[q, 0]) * peaks[q, 3]
    v = (y - peaks[q, 1]) * peaks[q, 4]
    e = u * u + v * v
    t = peaks[q, 2] * exp_neg(min(e, PEAK_CUTOFF))
    return t if e < PEAK_CUTOFF else 0.0


@njit(cache=True, inline="always")
def terrain_grid(x: float, y: float, gz: np.ndarray, gext: np.ndarray) -> float:
    """The bilinear height grid ``gz`` (ny, nx) over ``gext`` = (x0, x1, y0, y1) at ``(x, y)``
    (clamped to the grid)."""
    ny, nx = gz.shape
    fx = (x - gext[0]) / (gext[1] - gext[0]) * (nx - 1)
    fy = (y - gext[2]) / (gext[3] - gext[2]) * (ny - 1)
    fx = min(max(fx, 0.0), nx - 1.0)
    fy = min(max(fy, 0.0), ny - 1.0)
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    tx = fx - i
    ty = fy - j
    return (gz[j, i] * (1 - tx) + gz[j, i + 1] * tx) * (1 - ty) + (gz[j + 1, i] * (1 - tx) + gz[j + 1, i + 1] * tx) * ty


@njit(cache=True, inline="always")
def analytic_sum(sy: float, cy: float, sx: float, cr: float, sr: float, consts: np.ndarray) -> float:
    """The analytic baseline from its sines and cosines at ``(x, y)``: ``sy``, ``cy`` = sin y, cos y,
    ``sx`` = sin x, ``cr`` = cos(d r), ``sr`` = sin(g r) (r = |(x, y)|), summed in one order for
    :func:`terrain_analytic` (libm's) and :func:`terrain_analytic_sincos` (the kernel's own)."""
    return sy * consts[7] + cy * consts[8] + consts[1] * sx + consts[2] * cr + consts[4] * cy + consts[5] * sr


@njit(cache=True, inline="always")
def terrain_analytic(x: float, y: float, consts: np.ndarray) -> float:
    """The analytic baseline at ``(x, y)``; consts: a, b, c, d, e, f, g, cos(a), sin(a) (sin(y + a)
    from sin y and cos y)."""
    r = math.sqrt(x * x + y * y)
    sy = math.sin(y)
    cy = math.cos(y)
    return analytic_sum(sy, cy, math.sin(x), math.cos(consts[3] * r), math.sin(consts[6] * r), consts)


@njit(cache=True, inline="always")
def terrain_analytic_sincos(x: float, y: float, consts: np.ndarray) -> float:
    """:func:`terrain_analytic` with its sines and cosines by :func:`sincos` (each within 1 ulp of
    libm's, so the height within a few ulps of it) and no call or branch, so that a loop of it over
    samples runs 4 at a time; for ``analytic_in_range(x, y, consts)`` only."""
    r = math.sqrt(x * x + y * y)
    sy, cy = sincos(y)
    return analytic_sum(sy, cy, sincos(x)[0], sincos(consts[3] * r)[1], sincos(consts[6] * r)[0], consts)


@njit(cache=True, inline="always")
def analytic_in_range(x: float, y: float, consts: np.ndarray) -> bool:
    """Every argument of :func:`terrain_analytic_sincos`'s :func:`sincos` calls at ``(x, y)`` is
    inside its range (``|x|, |y| <= r``, ``|d r|``, ``|g r|`` below ``SINCOS_MAX``; False for inf and NaN)."""
    r = math.sqrt(x * x + y * y)
    return (r < SINCOS_MAX) & (abs(consts[3] * r) < SINCOS_MAX) & (abs(consts[6] * r) < SINCOS_MAX)


@njit(cache=True, inline="always")
def terrain_base(x: float, y: float, consts: np.ndarray, use_grid: bool, gz: np.ndarray, gext: np.ndarray) -> float:
    """The terrain's baseline at ``(x, y)``: the bilinear height grid, or the analytic surface."""
    return terrain_grid(x, y, gz, gext) if use_grid else terrain_analytic(x, y, consts)


@njit(cache=True, inline="always")
def base_needed(z2: float, cap: float, combine_max: bool) -> bool:
    """Whether the height at a point of peak sum ``z2`` needs the baseline: always under ``sum``;
    under ``max`` only below ``cap`` (``consts[9]``, a value the baseline never exceeds: at or
    above it, max(baseline, z2) is z2)."""
    return not combine_max or z2 < cap


@njit(cache=True, inline="always")
def combine_heights(z1: float, z2: float, combine_max: bool) -> float:
    """The terrain height from the baseline ``z1`` and the peak sum ``z2``: their max or sum."""
    return (z1 if z1 > z2 else z2) if combine_max else z1 + z2


@njit(cache=True, inline="always")
def terrain_h(
    x: float,
    y: float,
    consts: np.ndarray,
    peaks: np.ndarray,
    combine_max: bool,
    use_grid: bool,
    gz: np.ndarray,
    gext: np.ndarray,
) -> float:
    """The terrain height at ``(x, y)``: the baseline combined with the peaks (max or sum).
    ``consts`` from :func:`terrain_tables` (``consts[9]``: a value the baseline never exceeds, so
    that under ``max`` a peak sum at or above it is the height without evaluating the baseline)."""
    npk = peaks.shape[0]
    if npk == 0:
        return terrain_base(x, y, consts, use_grid, gz, gext)
    z2 = 0.0
    for q in range(npk):  # the peaks in order (adding a skipped peak's 0.0 changes no bit)
        z2 += peak_term(x, y, peaks, q)
    return terrain_combine(x, y, z2, consts, combine_max, use_grid, gz, gext)


@njit(cache=True, inline="always")
def terrain_combine(
    x: float,
    y: float,
    z2: float,
    consts: np.ndarray,
    combine_max: bool,
    use_grid: bool,
    gz: np.ndarray,
    gext: np.ndarray,
) -> float:
    """The terrain height at ``(x, y)`` from its peak sum ``z2``: the baseline combined with it."""
    h = z2
    if base_needed(z2, consts[9], combine_max):
        h = combine_heights(terrain_base(x, y, consts, use_grid, gz, gext), z2, combine_max)
    return h


@njit(cache=True, inline="always")
def terrain_clear(x: float, y: float, top: float, bounds: np.ndarray, frame: np.ndarray) -> bool:
    """True when the terrain at ``(x, y)`` is provably below ``top`` by the upper-bound table
    ``bounds`` (ny, nx) over the cells of ``frame`` = (x0, y0, nx / width, ny / height) (see
    :func:`terrain_bounds`); False outside the table or when the bound does not prove it."""
    fx = (x - frame[0]) * frame[2]
    fy = (y - frame[1]) * frame[3]
    ny, nx = bounds.shape
    if not (fx >= 0.0 and fx < nx and fy >= 0.0 and fy < ny):  # also False for NaN
        return False
    return top > bounds[int(fy), int(fx)]


@njit(cache=True, inline="always")
def seg_d2(wx: float, wy: float, wz: float, dx: float, dy: float, dz: float, dd: float) -> float:
    """Squared distance from the point ``w`` to the segment from the origin to ``d`` (``dd = d.d``)."""
    t = (wx * dx + wy * dy + wz * dz) / dd if dd > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    qx = wx - t * dx
    qy = wy - t * dy
    qz = wz - t * dz
    return qx * qx + qy * qy + qz * qz


@njit(cache=True, inline="always")
def seg_radars(
    x0: float,
    y0: float,
    z0: float,
    dx: float,
    dy: float,
    dz: float,
    dd: float,
    xlo: float,
    xhi: float,
    ylo: float,
    yhi: float,
    zlo: float,
    radars: np.ndarray,
) -> tuple[bool, float]:
    """Radar test of the segment ``(x0, y0, z0) + t (dx, dy, dz)`` (bounding box xlo..zlo):
    (inside any sphere, summed depth R - closest distance over the spheres it enters)."""
    hit = False
    dsum = 0.0
    for q in range(radars.shape[0]):
        cx = radars[q, 0]
        cy = radars[q, 1]
        R = radars[q, 2]
        if xlo > cx + R or xhi < cx - R or ylo > cy + R or yhi < cy - R or zlo > R:
            continue
        d2 = seg_d2(cx - x0, cy - y0, -z0, dx, dy, dz, dd)
        if d2 < R * R:
            hit = True
            dsum += R - math.sqrt(d2)
    return hit, dsum


@njit(cache=True, inline="always")
def seg_noflys(
    x0: float,
    y0: float,
    z0: float,
    dx: float,
    dy: float,
    dz: float,
    xlo: float,
    xhi: float,
    ylo: float,
    yhi: float,
    zlo: float,
    nofly: np.ndarray,
) -> tuple[bool, float]:
    """No-fly test of the segment: (inside any cylinder, summed depth R - closest horizontal
    distance of the part inside the zone's height slab)."""
    hit = False
    dsum = 0.0
    for q in range(nofly.shape[0]):
        cx = nofly[q, 0]
        cy = nofly[q, 1]
        R = nofly[q, 2]
        H = nofly[q, 3]
        if xlo > cx + R or xhi < cx - R or ylo > cy + R or yhi < cy - R or zlo > H:
            continue
        if dz == 0.0:
            if z0 >= 0.0 and z0 <= H:
                lo = 0.0
                hi = 1.0
            else:
                continue
        else:
            ta = (0.0 - z0) / dz
            tb = (H - z0) / dz
            lo = max(0.0, min(ta, tb))
            hi = min(1.0, max(ta, tb))
            if lo > hi:
                continue
        wx = cx - x0
        wy = cy - y0
        hh = dx * dx + dy * dy
        t = (wx * dx + wy * dy) / hh if hh > 0.0 else 0.0
        t = min(max(t, lo), hi)
        qx = wx - t * dx
        qy = wy - t * dy
        d2 = qx * qx + qy * qy
        if d2 < R * R:
            hit = True
            dsum += R - math.sqrt(d2)
    return hit, dsum


@njit(cache=True, inline="always")
def inside_rings(px: float, py: float, edges: np.ndarray, e0: int, e1: int) -> bool:
    """Even-odd crossing rule of the point against the ring edges ``edges[e0:e1]`` (x0, y0, x1, y1):
    the twin of :func:`uavplan_env.scenario.buildings.inside_rings`, the same arithmetic."""
    c = False
    for e in range(e0, e1):
        ay = edges[e, 1]
        by = edges[e, 3]
        if (ay > py) != (by > py):
            ax = edges[e, 0]
            if px < ax + (py - ay) * (edges[e, 2] - ax) / (by - ay):
                c = not c
    return c


@njit(cache=True, inline="always")
def seg_building(
    x0: float,
    y0: float,
    z0: float,
    dx: float,
    dy: float,
    dz: float,
    roof: float,
    edges: np.ndarray,
    e0: int,
    e1: int,
    ts: np.ndarray,
) -> tuple[bool, float]:
    """Exact test of the segment ``(x0, y0, z0) + t (dx, dy, dz)`` against one building (its ring
    edges ``edges[e0:e1]``, its roof): (inside the prism somewhere, the fraction of t in [0, 1]
    inside). The interval is clipped to z <= roof, split at its crossings of the edges (sorted
    into the scratch ``ts``, at least e1 - e0 + 2 long), and each piece's midpoint is tested by
    :func:`inside_rings` (a degenerate piece: its one point). The twin of
    :func:`uavplan_env.world.queries._building_pairs`, step by step."""
    if dz == 0.0:
        if z0 > roof:
            return False, 0.0
        lo = 0.0
        hi = 1.0
    else:
        tr = (roof - z0) / dz
        if dz > 0.0:
            lo = 0.0
            hi = min(1.0, tr)
        else:
            lo = max(0.0, tr)
            hi = 1.0
        if lo > hi:
            return False, 0.0
    m = 0
    for e in range(e0, e1):
        ax = edges[e, 0]
        ay = edges[e, 1]
        ex = edges[e, 2] - ax
        ey = edges[e, 3] - ay
        den = dx * ey - dy * ex
        if den != 0.0:
            wx = ax - x0
            wy = ay - y0
            t = (wx * ey - wy * ex) / den
            sp = (wx * dy - wy * dx) / den
            if sp >= 0.0 and sp <= 1.0 and t > lo and t < hi:
                k = m  # insertion sort: few crossings per building
                while k > 0 and ts[k - 1] > t:
                    ts[k] = ts[k - 1]
                    k -= 1
                ts[k] = t
                m += 1
    hit = False
    frac = 0.0
    a = lo
    for i in range(m + 1):
        b = ts[i] if i < m else hi
        tm = 0.5 * (a + b)
        if inside_rings(x0 + tm * dx, y0 + tm * dy, edges, e0, e1):
            hit = True
            frac += b - a
        a = b
    return hit, frac


@njit(cache=True, inline="always")
def grid_cell(v: float, lo: float, scale: float, n: int) -> int:
    """Cell index of a coordinate on one axis of the building grid, clamped to [0, n - 1]: the
    formula of :func:`uavplan_env.world.compiled._cells`."""
    return int(min(max((v - lo) * scale, 0.0), n - 1.0))


@njit(cache=True, inline="always")
def boxes_apart(
    xlo: float,
    xhi: float,
    ylo: float,
    yhi: float,
    zlo: float,
    bx0: float,
    bx1: float,
    by0: float,
    by1: float,
    top: float,
) -> bool:
    """A segment's box (x, y ranges, lowest z) and a prism's (footprint box ``bx0..by1``, roof
    ``top``) apart: the segment cannot meet the prism. Bitwise ``|`` of the five comparisons, no
    branch per comparison (which random segments mispredict)."""
    return (xlo > bx1) | (xhi < bx0) | (ylo > by1) | (yhi < by0) | (zlo > top)


@njit(cache=True, inline="always")
def seg_buildings(
    A: np.ndarray,
    B: np.ndarray,
    k0: int,
    k1: int,
    fr: np.ndarray,
    gn: np.ndarray,
    gstart: np.ndarray,
    gids: np.ndarray,
    gtop: np.ndarray,
    box: np.ndarray,
    edges: np.ndarray,
    estart: np.ndarray,
    ts: np.ndarray,
    hid: np.ndarray,
    hfr: np.ndarray,
    seen: np.ndarray,
) -> tuple[bool, float]:
    """Buildings test of the segments ``A[k] -> B[k]`` (rows x, y, z), k = k0 .. k1 - 1: (any of them
    inside a prism, the sum over them in order of the length inside the prisms).

    Per segment, only the buildings listed in the grid cells it passes through are visited, each
    once (``seen[b] == k``: the stamp k must be unique to the segment among the calls sharing
    ``seen``), and only those whose box (footprint box, z <= roof) meets the segment's get the
    exact test (:func:`seg_building`). The cells: along the segment's major axis (the larger of
    |dx|, |dy|), cell by cell, the minor-axis range the line spans over that cell's slab (slope at
    most 1, so rounding moves it by far less than the margin ``tol`` it is widened by), clamped to
    the segment's box. Every point of the segment lies in a visited cell by the cell formula
    (:func:`grid_cell`) that listed each building in every cell its box touches, so no building the
    segment meets is skipped. The fractions inside are summed in building order (kept sorted in the
    scratch ``hid``, ``hfr``), so the sum is the same bits whatever the grid (the reference sums in
    that order too). The grid and building arrays come one by one (``bgrid_frame``, ``bgrid_n``,
    ``bgrid_start``, ``bgrid_ids``, ``bgrid_top``, ``bldg_box``, ``bldg_edges``, ``bldg_start`` of the
    CompiledScenario), not as the struct. Cheap rejections before a building's exact test: the
    segment off the buildings' union box or above the highest roof (``bgrid_frame``; most
    intervals of a path over a city), above every roof of a cell (``bgrid_top``), the boxes apart
    (:func:`boxes_apart`), the footprint's box on one side of the segment's line.

    A run of segments per call, and the cell loop written out here rather than as a function per
    cell: an inlined call that takes arrays still moves their reference counts (atomic increments
    and decrements, about 50 ns per call for these arrays; issue 28: a call per cell made the city's
    building stage 4x slower, a call per interval 1.4x)."""
    fx0, fx1, fy0, fy1, ftop = fr[0], fr[1], fr[2], fr[3], fr[6]
    nx = gn[0]
    ny = gn[1]
    bad = False
    dsum = 0.0
    for k in range(k0, k1):
        x0 = A[k, 0]
        y0 = A[k, 1]
        z0 = A[k, 2]
        dx = B[k, 0] - x0
        dy = B[k, 1] - y0
        dz = B[k, 2] - z0
        x1 = x0 + dx
        y1 = y0 + dy
        xlo = min(x0, x1)
        xhi = max(x0, x1)
        ylo = min(y0, y1)
        yhi = max(y0, y1)
        zlo = min(z0, z0 + dz)
        if boxes_apart(xlo, xhi, ylo, yhi, zlo, fx0, fx1, fy0, fy1, ftop):
            continue
        # beyond side, far above the rounding of the products below, the footprint's box is wholly
        # on one side of the segment's line: a diagonal segment's box overlaps many buildings its
        # line misses
        side = 1e-9 * (abs(dx) + abs(dy)) * (1.0 + abs(x0) + abs(y0) + abs(dx) + abs(dy) + fr[7])
        xmajor = abs(dx) >= abs(dy)
        if xmajor:
            u0, du, ulo, uhi, fu, su, nu = x0, dx, xlo, xhi, fx0, fr[4], nx
            v0, dv, vlo, vhi, fv, sv, nv = y0, dy, ylo, yhi, fy0, fr[5], ny
        else:
            u0, du, ulo, uhi, fu, su, nu = y0, dy, ylo, yhi, fy0, fr[5], ny
            v0, dv, vlo, vhi, fv, sv, nv = x0, dx, xlo, xhi, fx0, fr[4], nx
        m0 = grid_cell(ulo, fu, su, nu)
        m1 = grid_cell(uhi, fu, su, nu)
        slope = dv / du if m1 > m0 else 0.0  # |slope| <= 1; m1 > m0 implies du != 0
        tol = 1e-7 / sv + 1e-12 * (abs(u0) + abs(du) + abs(v0) + abs(dv))
        nh = 0
        for m in range(m0, m1 + 1):
            if m0 == m1:
                a = vlo
                b = vhi
            else:
                ua = ulo if m == m0 else max(ulo, fu + m / su)
                ub = uhi if m == m1 else min(uhi, fu + (m + 1) / su)
                va = v0 + (ua - u0) * slope
                vb = v0 + (ub - u0) * slope
                a = max(min(va, vb) - tol, vlo)
                b = min(max(va, vb) + tol, vhi)
            n0 = grid_cell(a, fv, sv, nv)
            n1 = grid_cell(b, fv, sv, nv)
            for n in range(n0, n1 + 1):
                c = n * nx + m if xmajor else m * nx + n
                if zlo > gtop[c]:  # above every roof of the cell
                    continue
                for r in range(gstart[c], gstart[c + 1]):
                    bi = gids[r]
                    if seen[bi] == k:
                        continue
                    seen[bi] = k
                    if boxes_apart(xlo, xhi, ylo, yhi, zlo, box[bi, 0], box[bi, 1], box[bi, 2], box[bi, 3], box[bi, 4]):
                        continue
                    s0 = dx * (box[bi, 2] - y0) - dy * (box[bi, 0] - x0)
                    s1 = dx * (box[bi, 2] - y0) - dy * (box[bi, 1] - x0)
                    s2 = dx * (box[bi, 3] - y0) - dy * (box[bi, 0] - x0)
                    s3 = dx * (box[bi, 3] - y0) - dy * (box[bi, 1] - x0)
                    if ((s0 > side) & (s1 > side) & (s2 > side) & (s3 > side)) | (
                        (s0 < -side) & (s1 < -side) & (s2 < -side) & (s3 < -side)
                    ):
                        continue
                    h, f = seg_building(x0, y0, z0, dx, dy, dz, box[bi, 4], edges, estart[bi], estart[bi + 1], ts)
                    if h:
                        q = nh  # insertion by building id: hits are rare, a few per segment at most
                        while q > 0 and hid[q - 1] > bi:
                            hid[q] = hid[q - 1]
                            hfr[q] = hfr[q - 1]
                            q -= 1
                        hid[q] = bi
                        hfr[q] = f
                        nh += 1
        if nh:
            frac = 0.0
            for q in range(nh):
                frac += hfr[q]
            bad = True
            dsum += frac * math.sqrt(dx * dx + dy * dy + dz * dz)
    return bad, dsum


@njit(cache=True, inline="always")
def box_out(x: float, y: float, z: float, box: np.ndarray) -> float:
    """Summed distance of the point outside the check box per axis (0 inside)."""
    o = 0.0
    for a in range(3):  # selects, not branches (adding the 0.0 of an axis inside changes no bit)
        c = x if a == 0 else (y if a == 1 else z)
        lo = box[a, 0]
        hi = box[a, 1]
        o += (lo - c) if c < lo else ((c - hi) if c > hi else 0.0)
    return o


# ---------------------------------------------------------------------- stages, one per path or fleet
# Each stage is the compiled twin of the numpy reference function of the same name in
# uavplan_env.cost, for one path (one fleet for the clock and separation stages); tested stage by
# stage against it in tests/test_cost_backends.py.
#: The work arrays of :func:`arc_length_samples` (:func:`arc_work`): the four dense basis-weight
#: rows, then the dense polyline's x, y, z, its chord lengths and the running length before each
#: chord, each its own 1-D array (n_dense,); the chord of each sample (n_samples + 1,) int64, and the
#: sample fractions j / (n_samples - 1) (n_samples,).
ArcWork = tuple[
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
]


@njit(cache=True)
def arc_work(wts: np.ndarray, n: int) -> ArcWork:
    """Fresh work arrays of :func:`arc_length_samples` for the dense weights ``wts`` (4, n_dense)
    and paths of ``n`` samples:
    each weight row copied and each polyline row allocated on its own (one separate 1-D array per
    row is what lets LLVM vectorise the dense loops: rows of one 2-D scratch array measured about
    0.6 us per path slower), once per chunk of fleets, never per path."""
    m = wts.shape[1]
    tj = np.empty(n)
    for j in range(n):
        tj[j] = j / (n - 1)
    return (
        wts[0].copy(),
        wts[1].copy(),
        wts[2].copy(),
        wts[3].copy(),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(n + 1, dtype=np.int64),
        tj,
    )


@njit(cache=True, inline="always")
def arc_length_samples(
    Cu: np.ndarray,
    first: np.ndarray,
    spans: np.ndarray,
    w0r: np.ndarray,
    w1r: np.ndarray,
    w2r: np.ndarray,
    w3r: np.ndarray,
    dxs: np.ndarray,
    dys: np.ndarray,
    dzs: np.ndarray,
    cum: np.ndarray,
    cpre: np.ndarray,
    chord: np.ndarray,
    tj: np.ndarray,
    Su: np.ndarray,
) -> None:
    """The samples Su (n_samples, 3) equally spaced along the length of one path's spline, from its
    control points Cu (n_control, 3): the dense spline (banded basis ``first``, ``spans`` of the
    CompiledScenario, its weights ``w0r``..``w3r``), its chord lengths, their running sum with each
    sample's chord, and the inverse interpolation. The work arrays are :func:`arc_work`'s, in its
    order (the weight rows and the fractions ``tj`` = j / (n - 1) are read, the rest written), each
    passed on its own (see :func:`_fleet_range` on reference counts)."""
    n = Su.shape[0]
    M = first.shape[0]
    for b in range(spans.shape[0] - 1):  # rows of one span share their 4 control points
        f0 = first[spans[b]]
        c0x, c0y, c0z = Cu[f0, 0], Cu[f0, 1], Cu[f0, 2]
        c1x, c1y, c1z = Cu[f0 + 1, 0], Cu[f0 + 1, 1], Cu[f0 + 1, 2]
        c2x, c2y, c2z = Cu[f0 + 2, 0], Cu[f0 + 2, 1], Cu[f0 + 2, 2]
        c3x, c3y, c3z = Cu[f0 + 3, 0], Cu[f0 + 3, 1], Cu[f0 + 3, 2]
        for i0 in range(spans[b], spans[b + 1]):
            r = np.uint64(i0)  # an unsigned index: no wraparound select per access (which blocks SIMD)
            w0 = w0r[r]
            w1 = w1r[r]
            w2 = w2r[r]
            w3 = w3r[r]
            dxs[r] = w0 * c0x + w1 * c1x + w2 * c2x + w3 * c3x
            dys[r] = w0 * c0y + w1 * c1y + w2 * c2y + w3 * c3y
            dzs[r] = w0 * c0z + w1 * c1z + w2 * c2z + w3 * c3z
    cum[0] = 0.0
    for i in range(1, M):  # chord lengths first (no carried dependency: vectorises) ...
        ex = dxs[i] - dxs[i - 1]
        ey = dys[i] - dys[i - 1]
        ez = dzs[i] - dzs[i - 1]
        cum[i] = math.sqrt(ex * ex + ey * ey + ez * ez)
    # ... the length in 4 running sums (4 independent chains of additions instead of one; it
    # differs from the one running sum in the last bits only, and the last sample is clamped to
    # the polyline's end either way) ...
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    a3 = 0.0
    i = 1
    while i + 3 < M:
        a0 += cum[i]
        a1 += cum[i + 1]
        a2 += cum[i + 2]
        a3 += cum[i + 3]
        i += 4
    while i < M:
        a0 += cum[i]
        i += 1
    Ld = (a0 + a1) + (a2 + a3)
    # ... then the running sum of the chords, and each sample j on the chord where the running sum
    # first exceeds its arc length s_j = Ld j / (n - 1) (numpy.searchsorted's side="right" less
    # one, as the reference; the last chord takes the rest), without a branch per chord: chord i
    # writes its index at the first sample whose arc length exceeds the running sum before it,
    # cpre_i (slot floor(cpre_i (n - 1) / Ld) + 1, at most n; a chord holding no sample is
    # overwritten by the next), and a running maximum from chord 1 gives every sample the last
    # chord written at or before it. Where s_j = cpre_i up to rounding a sample may fall on the
    # neighbouring chord at its end (fraction 1 or 0: the same point to rounding). The branchy
    # merge it replaces (a loop over the chords with a rarely taken, badly predicted emission) was
    # 2.9 us per path, this 2.0. The running sum advances by groups of 4 chords,
    # c_{4g+4} = c_{4g} + ((x1 + x2) + (x3 + x4)), with the sums inside a group off that chain
    # (c + x1, c + (x1 + x2), then + x3): one dependent addition per 4 chords instead of one per
    # chord (the chain of 792 additions, 3 cycles each, bound the stage); it differs from the one
    # running sum in the last bits only.
    inv = (n - 1) / Ld if Ld > 0.0 else 0.0
    for j in range(n + 1):
        chord[j] = 0
    c = 0.0
    G = (M - 1) // 4
    for g in range(G):
        i0 = 4 * g + 1
        q0 = np.uint64(i0)
        q1 = q0 + np.uint64(1)
        q2 = q0 + np.uint64(2)
        q3 = q0 + np.uint64(3)
        x1 = cum[q0]
        x2 = cum[q1]
        x3 = cum[q2]
        x12 = x1 + x2
        c1 = c + x1
        c2 = c + x12
        c3 = c2 + x3
        cpre[q0] = c
        cpre[q1] = c1
        cpre[q2] = c2
        cpre[q3] = c3
        chord[np.uint64(min(int(c * inv) + 1, n))] = i0
        chord[np.uint64(min(int(c1 * inv) + 1, n))] = i0 + 1
        chord[np.uint64(min(int(c2 * inv) + 1, n))] = i0 + 2
        chord[np.uint64(min(int(c3 * inv) + 1, n))] = i0 + 3
        c = c + (x12 + (x3 + cum[q3]))
    for i in range(4 * G + 1, M):  # the chords after the last group of 4, one by one
        cpre[i] = c
        chord[np.uint64(min(int(c * inv) + 1, n))] = i
        c = c + cum[i]
    top = 1
    for j in range(n):
        top = max(top, chord[j])
        k = np.uint64(top)
        km = np.uint64(top - 1)
        sl = cum[k]
        f = (Ld * tj[j] - cpre[k]) / sl if sl > 0.0 else 0.0
        f = min(max(f, 0.0), 1.0)
        Su[j, 0] = dxs[km] + f * (dxs[k] - dxs[km])
        Su[j, 1] = dys[km] + f * (dys[k] - dys[km])
        Su[j, 2] = dzs[km] + f * (dzs[k] - dzs[km])


@njit(cache=True, inline="always")
def sample_terms(
    Su: np.ndarray,
    box: np.ndarray,
    min_clear: float,
    combine_max: bool,
    use_grid: bool,
    gz: np.ndarray,
    gext: np.ndarray,
    consts: np.ndarray,
    pinv: np.ndarray,
    bounds: np.ndarray,
    frame: np.ndarray,
    idx: np.ndarray,
    hx: np.ndarray,
    hy: np.ndarray,
    hz: np.ndarray,
    ht: np.ndarray,
) -> tuple[float, bool, float, bool, float]:
    """Per-sample quantities of one path's samples Su (n, 3): (variance of z, terrain violated,
    terrain depth, map box violated, map box depth), against the map box ``box`` (3, 2) and the
    terrain (``min_clear``, ``combine_max``, ``use_grid``, ``gz``, ``gext``: the CompiledScenario's
    ``min_clearance``, ``combine_max``, ``use_grid``, ``grid_z``, ``grid_extent``); ``consts``,
    ``pinv`` from ``terrain_tables``,
    ``bounds``, ``frame`` from ``terrain_bounds``: a sample that the bound table proves to be more
    than ``min_clearance`` above the ground adds nothing to the terrain terms, so its exact height
    (the costly part: five sines and cosines, one exp per peak) is not computed.

    The heights of the other samples are computed together, peak by peak over those samples (their
    indices gathered into the scratch ``idx`` (n,) int64, their x and y into ``hx``, ``hy`` and their peak
    sums into ``hz``, each (n + 3,)): that loop
    has no call and no branch (:func:`peak_term`), so it runs on 4 samples at a time; each sum
    still adds the peaks in order, as :func:`terrain_h` does, to the same bits. The analytic
    baseline is then computed for them 4 at a time too (:func:`terrain_analytic_sincos`), each
    combined with its peak sum into ``ht`` (n + 3,); a sample outside :func:`sincos`'s range gets
    libm's baseline instead, and the bilinear grid is read sample by sample."""
    n = Su.shape[0]
    zsum = 0.0
    osum = 0.0
    obad = False
    m = 0
    for k in range(n):
        x = Su[k, 0]
        y = Su[k, 1]
        z = Su[k, 2]
        zsum += z
        if not terrain_clear(x, y, z - min_clear, bounds, frame):
            idx[m] = k
            m += 1
        o = box_out(x, y, z, box)
        if o > 0.0:
            obad = True
            osum += o
    mp = (m + 3) // 4 * 4  # whole vectors of 4: the padding repeats the last sample
    for i in range(mp):
        k = idx[min(i, m - 1)]
        hx[i] = Su[k, 0]
        hy[i] = Su[k, 1]
        hz[i] = 0.0
    for q in range(pinv.shape[0]):
        for i in range(mp):
            hz[i] += peak_term(hx[i], hy[i], pinv, q)
    cap = consts[9]
    if use_grid:
        for i in range(m):
            # terrain_combine written out: an inlined function with a branch that takes arrays keeps
            # their reference-count calls (atomics) around every call, here 4-6 per sample
            z2 = hz[i]
            h = z2
            if base_needed(z2, cap, combine_max):
                h = combine_heights(terrain_grid(hx[i], hy[i], gz, gext), z2, combine_max)
            ht[i] = h
    else:
        # the analytic baseline by sincos, 4 samples at a time: for every sample, not only those
        # base_needed picks (under max, a peak sum at or above the cap is above the baseline, so
        # max(baseline, peak sum) is the peak sum either way); a sample beyond sincos's range (far
        # outside any map, or not finite) then gets libm's baseline, as terrain_combine computes it
        nfar = 0
        for i in range(mp):
            x = hx[i]
            y = hy[i]
            ht[i] = combine_heights(terrain_analytic_sincos(x, y, consts), hz[i], combine_max)
            nfar += not analytic_in_range(x, y, consts)
        if nfar:
            for i in range(m):
                if not analytic_in_range(hx[i], hy[i], consts):
                    z2 = hz[i]
                    h = z2
                    if base_needed(z2, cap, combine_max):
                        h = combine_heights(terrain_analytic(hx[i], hy[i], consts), z2, combine_max)
                    ht[i] = h
    tgap = 0.0
    tbad = False
    for i in range(m):
        g = min_clear - (Su[idx[i], 2] - ht[i])
        if g > 0.0:
            tbad = True
            tgap += g
    zmean = zsum / n
    zvar = 0.0
    for k in range(n):
        dz = Su[k, 2] - zmean
        zvar += dz * dz
    return zvar / n, tbad, tgap / n, obad, osum / n


#: The work arrays of :func:`segment_terms` (:func:`seg_work`): the samples' x, y, z (n,) (each
#: interval's start); each interval's offset dx, dy, dz, its squared length, and its summed radar
#: and no-fly depths, each (n - 1,); the indices of the intervals steeper than the climb limit
#: (n - 1,) int64; then those of :func:`turn_terms` (which reads the offsets): each turn's clamped
#: cosine (n - 1,) and the indices of the turns sharper than the limit (n - 1,) int64; and each
#: interval's squared horizontal length (the climb test's, and every no-fly zone's) and the
#: fraction at which it crosses the ground plane z = 0 (:func:`nofly_zones`), each (n - 1,).
SegWork = tuple[
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
]


@njit(cache=True)
def seg_work(n: int) -> SegWork:
    """Fresh work arrays of :func:`segment_terms` for paths of ``n`` samples (separate 1-D arrays,
    so that the zone loops vectorise), once per chunk of fleets."""
    m = max(n - 1, 1)
    return (
        np.empty(m + 1),
        np.empty(m + 1),
        np.empty(m + 1),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m, dtype=np.int64),
        np.empty(m),
        np.empty(m, dtype=np.int64),
        np.empty(m),
        np.empty(m),
    )


@njit(cache=True, inline="always")
def zone_near(
    x0: float, y0: float, z0: float, dx: float, dy: float, dz: float, cx: float, cy: float, R: float, top: float
) -> bool:
    """The box prefilter of :func:`seg_radars` and :func:`seg_noflys` as a mask (no branch, so the
    zone loops vectorise): the segment's bounding box meets the zone's, ``(cx, cy)`` +- ``R``
    horizontally and below ``top`` (R for a radar's sphere, H for a no-fly cylinder)."""
    return (
        (min(x0, x0 + dx) <= cx + R)
        & (max(x0, x0 + dx) >= cx - R)
        & (min(y0, y0 + dy) <= cy + R)
        & (max(y0, y0 + dy) >= cy - R)
        & (min(z0, z0 + dz) <= top)
    )


@njit(cache=True, inline="always")
def radar_zones(
    radars: np.ndarray,
    nseg: int,
    x0s: np.ndarray,
    y0s: np.ndarray,
    z0s: np.ndarray,
    exs: np.ndarray,
    eys: np.ndarray,
    ezs: np.ndarray,
    dds: np.ndarray,
    rsum: np.ndarray,
) -> bool:
    """Every radar against every interval of a path (starts ``x0s``.., offsets ``exs``.., squared
    lengths ``dds``, laid out by :func:`segment_terms`): adds
    each interval's depth ``R - closest distance`` to its radar sum (0.0 where it stays outside);
    True when any interval enters a sphere. :func:`seg_radars`'s tests, box prefilter included,
    as masks instead of branches (so the loop runs 4 intervals at a time): the same bits. A radar
    that no interval's box comes near (:func:`zone_near`, counted without a branch first) is
    skipped whole (its loop would add 0.0 to every sum). One call per path with the zones' loop
    inside: an inlined call that takes arrays may increment and decrement their reference counts
    (atomics), which a call per zone paid on all of them."""
    hit_any = False
    for q in range(radars.shape[0]):
        cx = radars[q, 0]
        cy = radars[q, 1]
        R = radars[q, 2]
        m = 0
        for k in range(nseg):
            m += zone_near(x0s[k], y0s[k], z0s[k], exs[k], eys[k], ezs[k], cx, cy, R, R)
        if m == 0:
            continue
        for k in range(nseg):
            x0 = x0s[k]
            y0 = y0s[k]
            z0 = z0s[k]
            dx = exs[k]
            dy = eys[k]
            dz = ezs[k]
            near = zone_near(x0, y0, z0, dx, dy, dz, cx, cy, R, R)
            d2 = seg_d2(cx - x0, cy - y0, -z0, dx, dy, dz, dds[k])
            hit = near & (d2 < R * R)
            rsum[k] += R - math.sqrt(d2) if hit else 0.0
            hit_any |= hit
    return hit_any


@njit(cache=True, inline="always")
def nofly_zones(
    nofly: np.ndarray,
    nseg: int,
    x0s: np.ndarray,
    y0s: np.ndarray,
    z0s: np.ndarray,
    exs: np.ndarray,
    eys: np.ndarray,
    ezs: np.ndarray,
    hhs: np.ndarray,
    tas: np.ndarray,
    nsum: np.ndarray,
) -> bool:
    """Every no-fly zone against every interval of a path: :func:`seg_noflys`'s tests (box
    prefilter, clipping to the height slab, closest horizontal approach) as masks, adding each
    interval's depth to its no-fly sum; True when any interval enters a cylinder (``hhs``: the
    intervals' squared horizontal lengths; ``tas``: scratch, where each crosses z = 0). The same
    bits; a zone no interval comes near is skipped whole, as in :func:`radar_zones`."""
    hit_any = False
    if nofly.shape[0]:  # where each interval crosses z = 0: the same for every zone
        for k in range(nseg):
            dz = ezs[k]
            tas[k] = (0.0 - z0s[k]) / (1.0 if dz == 0.0 else dz)
    for q in range(nofly.shape[0]):
        cx = nofly[q, 0]
        cy = nofly[q, 1]
        R = nofly[q, 2]
        H = nofly[q, 3]
        m = 0
        for k in range(nseg):
            m += zone_near(x0s[k], y0s[k], z0s[k], exs[k], eys[k], ezs[k], cx, cy, R, H)
        if m == 0:
            continue
        for k in range(nseg):
            x0 = x0s[k]
            y0 = y0s[k]
            z0 = z0s[k]
            dx = exs[k]
            dy = eys[k]
            dz = ezs[k]
            near = zone_near(x0, y0, z0, dx, dy, dz, cx, cy, R, H)
            flat = dz == 0.0
            dzs = 1.0 if flat else dz
            ta = tas[k]
            tb = (H - z0) / dzs
            lo = 0.0 if flat else max(0.0, min(ta, tb))
            hi = 1.0 if flat else min(1.0, max(ta, tb))
            slab = ((z0 >= 0.0) & (z0 <= H)) if flat else (lo <= hi)
            wx = cx - x0
            wy = cy - y0
            hh = hhs[k]
            t = (wx * dx + wy * dy) / (hh if hh > 0.0 else 1.0)
            t = t if hh > 0.0 else 0.0
            t = min(max(t, lo), hi)
            qx = wx - t * dx
            qy = wy - t * dy
            d2 = qx * qx + qy * qy
            hit = near & slab & (d2 < R * R)
            nsum[k] += R - math.sqrt(d2) if hit else 0.0
            hit_any |= hit
    return hit_any


@njit(cache=True, inline="always")
def segment_terms(
    Su: np.ndarray,
    radars: np.ndarray,
    nofly: np.ndarray,
    tan_climb: float,
    climb_max: float,
    leg_eps: float,
    seg_u: np.ndarray,
    x0s: np.ndarray,
    y0s: np.ndarray,
    z0s: np.ndarray,
    exs: np.ndarray,
    eys: np.ndarray,
    ezs: np.ndarray,
    dds: np.ndarray,
    rs: np.ndarray,
    ns: np.ndarray,
    steep: np.ndarray,
    hhs: np.ndarray,
    tas: np.ndarray,
) -> tuple[float, bool, float, bool, float, bool, float, float]:
    """Per-interval quantities of one path's samples Su (n, 3) against the zones ``radars``,
    ``nofly`` and the climb limit of its UAV (``tan_climb`` = CompiledScenario.tan_climb_max[u],
    ``climb_max``; intervals not longer than ``leg_eps`` carry no direction): (length, radar
    violated, radar depth, no-fly violated, no-fly depth, climb violated, climb depth, steepest
    angle in rad), exact segment tests with bounding-box prefilters; writes the interval lengths
    into seg_u (n-1,). The other arrays are :func:`seg_work`'s scratch, in its order.

    The intervals are first laid out as arrays (``x0s``..), then each zone is tested against all of
    them in one branch-free loop (:func:`radar_zones`, :func:`nofly_zones`); every interval's depths
    still add up over the zones in their order, and the path's over the intervals in theirs, as
    interval by interval (:func:`seg_radars`, :func:`seg_noflys`): the same bits."""
    nseg = Su.shape[0] - 1
    for k in range(nseg + 1):  # the samples as three arrays: the strided loads once, ...
        x0s[k] = Su[k, 0]
        y0s[k] = Su[k, 1]
        z0s[k] = Su[k, 2]
    for k in range(nseg):  # ... then the intervals 4 at a time (unsigned indices: no wraparound select)
        r = np.uint64(k)
        r1 = np.uint64(k + 1)
        dx = x0s[r1] - x0s[r]
        dy = y0s[r1] - y0s[r]
        dz = z0s[r1] - z0s[r]
        exs[r] = dx
        eys[r] = dy
        ezs[r] = dz
        hhs[r] = dx * dx + dy * dy
        dd = dx * dx + dy * dy + dz * dz
        dds[r] = dd
        seg_u[r] = math.sqrt(dd)
        rs[r] = 0.0
        ns[r] = 0.0
    tan2 = tan_climb * tan_climb
    # one pass without a data-dependent branch (selects; the steep intervals' indices written
    # at a running count), then the flight-path angle of the steep ones only, in interval order:
    # the same bits as the interval-by-interval branches, which mispredicted on random paths
    L = 0.0
    smax = 0.0
    nsteep = 0
    for k in range(nseg):
        sl = seg_u[k]
        L += sl
        # squared forms (no sqrt per interval): |dz| > tan(c) h  <=>  dz^2 > tan(c)^2 h^2
        dz = ezs[k]
        h2 = hhs[k]
        dz2 = dz * dz
        ok = sl > leg_eps
        steep[np.uint64(nsteep)] = k
        nsteep += ok & (dz2 > tan2 * h2)
        slope = dz2 / (h2 if h2 > 0.0 else 1.0)
        slope = slope if h2 > 0.0 else math.inf
        smax = slope if ok & (dz2 > smax * h2) else smax  # the steepest by its squared slope dz^2 / h^2
    cbad = nsteep > 0
    # each steep interval's depth, atan2(|dz|, h) - limit as atan_pos(|dz| / h) (within 1 ulp of
    # libm's atan2), in tas (nofly_zones' scratch, written after): the slopes gathered first, so
    # that the atan loop reads contiguous memory and runs 4 at a time; then summed in interval order
    for i in range(nsteep):
        j = np.uint64(steep[i])  # unsigned: no wraparound select per access
        h = math.sqrt(hhs[j])
        tas[i] = abs(ezs[j]) / h if h > 0.0 else math.inf  # a vertical interval: pi/2
    for i in range(nsteep):
        tas[i] = max(atan_pos(tas[i]) - climb_max, 0.0)
    csum = 0.0
    for i in range(nsteep):
        csum += tas[i]
    rbad = radar_zones(radars, nseg, x0s, y0s, z0s, exs, eys, ezs, dds, rs)
    nbad = nofly_zones(nofly, nseg, x0s, y0s, z0s, exs, eys, ezs, hhs, tas, ns)
    rsum = 0.0
    nsum = 0.0
    for k in range(nseg):
        rsum += rs[k]
        nsum += ns[k]
    return L, rbad, rsum / nseg, nbad, nsum / nseg, cbad, csum, math.atan(math.sqrt(smax))


@njit(cache=True, inline="always")
def building_terms(
    Su: np.ndarray,
    fr: np.ndarray,
    gn: np.ndarray,
    gstart: np.ndarray,
    gids: np.ndarray,
    gtop: np.ndarray,
    box: np.ndarray,
    edges: np.ndarray,
    estart: np.ndarray,
    ts: np.ndarray,
    hid: np.ndarray,
    hfr: np.ndarray,
    seen: np.ndarray,
) -> tuple[bool, float]:
    """The buildings along one path's samples Su (n, 3): (violated, depth = summed length inside the
    prisms over the intervals / their number), by :func:`seg_buildings` on all intervals in one
    call; ``fr`` .. ``estart``: the CompiledScenario's ``bgrid_frame``, ``bgrid_n``,
    ``bgrid_start``, ``bgrid_ids``, ``bgrid_top``, ``bldg_box``, ``bldg_edges``, ``bldg_start``;
    ``ts`` (at least ``bldg_max_edges + 2``), ``hid``, ``hfr``, ``seen`` (n_bldg,): scratch
    (``seen`` is reset here: interval k stamps k)."""
    nseg = Su.shape[0] - 1
    seen[:] = -1
    bad, dsum = seg_buildings(
        Su[:-1], Su[1:], 0, nseg, fr, gn, gstart, gids, gtop, box, edges, estart, ts, hid, hfr, seen
    )
    return bad, dsum / nseg


@njit(cache=True, inline="always")
def turn_terms(
    seg_u: np.ndarray,
    cos_max: float,
    theta_max: float,
    eps: float,
    exs: np.ndarray,
    eys: np.ndarray,
    ezs: np.ndarray,
    cw: np.ndarray,
    sharp: np.ndarray,
) -> tuple[float, bool, float, float]:
    """The turning angles of one path from its interval offsets ``exs``, ``eys``, ``ezs`` (written
    by :func:`segment_terms` just before) and lengths seg_u (n-1,), against its UAV's turn limit
    (``cos_max`` = CompiledScenario.cos_theta_max[u], ``theta_max``; intervals not longer than
    ``eps`` are degenerate; ``cw`` (n - 1,), ``sharp`` (n - 1,) int64: scratch):
    (J_curve, turn violated, turn depth, largest angle in rad); degenerate intervals skipped (a
    turn is between an interval and the last non-degenerate one before it).

    Without a degenerate interval (every path but a few), the cosines of all turns are computed
    first in a loop with no branch (it runs 4 turns at a time: their divisions were most of the
    stage), then summed in order with the sharp turns' indices written at a running count, then
    the ``acos`` of those only: the same bits as the turn-by-turn loop, which runs otherwise."""
    nseg = seg_u.shape[0]
    ndeg = 0
    for i in range(nseg):
        ndeg += seg_u[i] <= eps
    cv = 0.0
    ex = 0.0
    bad = False
    cmin = 1.0
    if ndeg == 0:
        for i in range(nseg - 1):
            r = np.uint64(i)  # unsigned indices: no wraparound select per access (which blocks SIMD)
            r1 = np.uint64(i + 1)
            c = (exs[r] * exs[r1] + eys[r] * eys[r1] + ezs[r] * ezs[r1]) / (seg_u[r] * seg_u[r1])
            cw[r] = min(max(c, -1.0), 1.0)
        nsharp = 0
        for i in range(nseg - 1):
            c = cw[i]
            cv += 1.0 - c
            cmin = min(cmin, c)
            sharp[np.uint64(nsharp)] = i
            nsharp += c < cos_max
        bad = nsharp > 0
        for k in range(nsharp):
            ex += max(math.acos(cw[sharp[k]]) - theta_max, 0.0)
        return cv, bad, ex, math.acos(cmin)
    have = False
    ax = 0.0
    ay = 0.0
    az = 0.0
    na = 0.0
    for i in range(nseg):
        bx = exs[i]
        by = eys[i]
        bz = ezs[i]
        nb = seg_u[i]
        if nb <= eps:
            continue
        if have:
            c = (ax * bx + ay * by + az * bz) / (na * nb)
            c = min(max(c, -1.0), 1.0)
            cv += 1.0 - c
            cmin = min(cmin, c)
            if c < cos_max:
                bad = True
                ex += max(math.acos(c) - theta_max, 0.0)
        ax = bx
        ay = by
        az = bz
        na = nb
        have = True
    return cv, bad, ex, math.acos(cmin)


@njit(cache=True, inline="always")
def clock_positions(
    Sp: np.ndarray,
    Lp: np.ndarray,
    seg: np.ndarray,
    synchronous: bool,
    ratio: np.ndarray,
    act: np.ndarray,
    tj: np.ndarray,
    pos: np.ndarray,
) -> None:
    """Where each active UAV of one fleet is at the shared clock's ticks, from its samples Sp (U,
    n, 3), lengths Lp (U,), interval lengths seg (U, n-1), speed ratios ``ratio`` (U,)
    (``CompiledScenario.speed_ratio``) and active flags ``act`` (U,) bool; the clock ends at the
    last active UAV's arrival, ``max_u Lp[u] / ratio[u]``. ``tj`` (n,): the tick fractions j / (n -
    1) (:func:`arc_work`'s, the same bits as dividing here). Writes UAV u's position at tick j to
    ``pos`` (3 U n,) at ``u n + j`` (x), ``U n + u n + j`` (y) and ``2 U n + u n + j`` (z): one
    block per axis, so that :func:`separation_terms` reads a pair's offsets 4 ticks at a time; an
    inactive UAV's entries are not written.

    Each tick's interval is found by the merge over the running sum of the interval lengths. Its
    while loop mispredicts on some ticks, but the branch-free searches tried took more
    instructions per tick and measured slower in a scratch loop over in-cache fleets: a guess of
    each tick's interval from the running sums checked by a window of 2 intervals (with the
    merge as its fallback), and each interval writing its index at its first tick followed by a
    running maximum."""
    U, n = Sp.shape[0], Sp.shape[1]
    oy = np.uint64(U * n)
    oz = np.uint64(2 * U * n)
    Lmax = 0.0
    for u in range(U):
        if act[u]:
            Lmax = max(Lmax, Lp[u] / ratio[u])
    for u in range(U):
        if not act[u]:
            continue
        Lu = Lp[u]
        Lr = Lmax * ratio[u]
        k = 0
        c0 = 0.0
        o = u * n
        for j in range(n):
            tau = tj[j]
            s = tau * Lu if synchronous else min(tau * Lr, Lu)
            while k < n - 2 and c0 + seg[u, k] <= s:
                c0 += seg[u, k]
                k += 1
            sl = seg[u, k]
            f = (s - c0) / sl if sl > 0.0 else 0.0
            f = min(max(f, 0.0), 1.0)
            e = np.uint64(o + j)
            pos[e] = Sp[u, k, 0] + f * (Sp[u, k + 1, 0] - Sp[u, k, 0])
            pos[oy + e] = Sp[u, k, 1] + f * (Sp[u, k + 1, 1] - Sp[u, k, 1])
            pos[oz + e] = Sp[u, k, 2] + f * (Sp[u, k + 1, 2] - Sp[u, k, 2])


_ABS_BITS = np.int64(0x7FFFFFFFFFFFFFFF)


@njit(cache=True, inline="always")
def separation_terms(
    pos: np.ndarray,
    safe: float,
    act: np.ndarray,
    pv: np.ndarray,
    pd: np.ndarray,
    flags: np.ndarray,
    prefilter: bool = True,
) -> None:
    """Pair verdicts pv (U, U) and depths pd (U, U), upper triangle, of one fleet's clock positions
    ``pos`` (3 U n,: one block per axis, :func:`clock_positions`): the
    exact closest approach over each tick interval against ``safe``; a pair with an inactive UAV
    (``act`` (U,) bool) is not written (it stays clear).

    Prefilter: a tick interval over which the pair's offset stays beyond ``lim`` on one axis
    (both ends on the same side) is farther apart than ``safe`` throughout, so its exact test is
    skipped; ``lim`` exceeds ``safe`` by 1e-9 of it plus 1e-10 of the largest coordinate of the
    active UAVs, far above the rounding of the exact test, so a skipped interval is one the test
    would pass (``prefilter=False``: every interval tested, for the bit-identity test). A NaN
    coordinate makes ``lim`` NaN: nothing is skipped (a NaN offset fails the exact test anyway).

    Random fleets come within ``lim`` on every axis over few of a pair's tick intervals, so
    the stage is mostly the prefilter's scan, which runs without a branch in two loops of 4 at a
    time: each tick's side of the limit on each axis as 6 bits (``flags`` (n,) int64, scratch:
    offset above ``lim``, below ``-lim``, for x, y, z), then each interval is skipped where its
    two ticks share a bit, which finds the first and the last interval not skipped; only that span
    is walked in order with the prefilter's branch and the exact tests (the intervals outside it
    are skipped ones: the same bits). The largest coordinate is an integer maximum
    over the bits of the absolute values (non-negative doubles order as their bits: a
    vectorised maximum, where a float maximum is a chain of selects)."""
    U = act.shape[0]
    n = pos.shape[0] // (3 * U)
    oy = np.uint64(U * n)
    oz = np.uint64(2 * U * n)
    safe2 = safe * safe
    top = np.int64(0)
    for u in range(U):
        if act[u]:  # an inactive UAV's entries are not written
            for e in range(u * n, (u + 1) * n):
                r = np.uint64(e)
                bx = _bits_from_f64(pos[r]) & _ABS_BITS  # type: ignore[call-arg]  # an intrinsic, called compiled
                by = _bits_from_f64(pos[oy + r]) & _ABS_BITS
                bz = _bits_from_f64(pos[oz + r]) & _ABS_BITS
                top = max(top, max(bx, max(by, bz)))
    big: float = _f64_from_bits(top)  # type: ignore[call-arg]  # an intrinsic, called compiled
    lim = safe * (1.0 + 1e-9) + 1e-10 * big if prefilter else math.inf
    for i in range(U):
        for jj in range(i + 1, U):
            if not (act[i] and act[jj]):
                continue
            a = np.uint64(i * n)
            b = np.uint64(jj * n)
            for j in range(n):  # each tick's side of the limit, per axis and sign
                q0 = np.uint64(j)
                rx = pos[a + q0] - pos[b + q0]
                ry = pos[oy + a + q0] - pos[oy + b + q0]
                rz = pos[oz + a + q0] - pos[oz + b + q0]
                flags[q0] = (
                    np.int64(rx > lim)
                    | (np.int64(rx < -lim) << 1)
                    | (np.int64(ry > lim) << 2)
                    | (np.int64(ry < -lim) << 3)
                    | (np.int64(rz > lim) << 4)
                    | (np.int64(rz < -lim) << 5)
                )
            lo = n  # the first and the last interval the prefilter does not skip
            hi = -1
            for j in range(n - 1):  # skipped: both ticks beyond the limit on one side of one axis
                far = (flags[np.uint64(j)] & flags[np.uint64(j + 1)]) != 0
                lo = min(lo, n if far else j)
                hi = max(hi, -1 if far else j)
            bad = False
            dsum = 0.0
            for j in range(lo, hi + 1):
                q0 = np.uint64(j)
                q1 = np.uint64(j + 1)
                r0x = pos[a + q0] - pos[b + q0]
                r0y = pos[oy + a + q0] - pos[oy + b + q0]
                r0z = pos[oz + a + q0] - pos[oz + b + q0]
                r1x = pos[a + q1] - pos[b + q1]
                r1y = pos[oy + a + q1] - pos[oy + b + q1]
                r1z = pos[oz + a + q1] - pos[oz + b + q1]
                if not (
                    (r0x > lim and r1x > lim)
                    or (r0x < -lim and r1x < -lim)
                    or (r0y > lim and r1y > lim)
                    or (r0y < -lim and r1y < -lim)
                    or (r0z > lim and r1z > lim)
                    or (r0z < -lim and r1z < -lim)
                ):
                    dx = r1x - r0x
                    dy = r1y - r0y
                    dz = r1z - r0z
                    # closest approach of r0 + t d (t in [0, 1]) to the origin
                    d2 = seg_d2(-r0x, -r0y, -r0z, dx, dy, dz, dx * dx + dy * dy + dz * dz)
                    if d2 < safe2:
                        bad = True
                        dsum += safe - math.sqrt(d2)
            pv[i, jj] = bad
            pd[i, jj] = dsum / (n - 1)


#: The per-thread work arrays of the fleet kernel (:func:`fleet_work`): the arc-length stage's
#: (:data:`ArcWork`), the interval lengths (n_uav, n - 1), the building stage's scratch and the
#: clock positions (3 n_uav n,: one block per axis, :func:`clock_positions`) and the separation
#: stage's tick flags (n,) int64 (:func:`separation_terms`), the terrain stage's
#: scratch (:func:`sample_terms`), the segment stage's (:func:`segment_terms`) and a fleet's
#: samples (n_uav, n, 3) when the caller keeps none (``raw_numba(..., samples=False)``).
FleetWork = tuple[
    ArcWork,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    SegWork,
    np.ndarray,
]


@njit(cache=True)
def fleet_work(cs: CompiledScenario, U: int) -> FleetWork:
    """Fresh work arrays for scoring fleets of ``U`` UAVs of ``cs`` (:data:`FleetWork`), allocated
    once per chunk of fleets (a thread's share), never per fleet."""
    n = cs.n_samples
    nb = cs.bldg_box.shape[0]
    return (
        arc_work(cs.dense_weights, n),
        np.empty((U, n - 1)),
        np.empty(cs.bldg_max_edges + 2),
        np.empty(nb, dtype=np.int64),
        np.empty(nb),
        np.empty(nb, dtype=np.int64),
        np.empty(3 * U * n),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(n + 3),
        np.empty(n + 3),
        np.empty(n + 3),
        np.empty(n + 3),
        seg_work(n),
        np.empty((U, n, 3)),
    )


@njit(cache=True)
def baseline_cap(cs: CompiledScenario) -> float:
    """A value the terrain baseline never exceeds: the largest grid node, or ``1 + |b| + |c| + |e|
    + |f|`` for the analytic surface (``|sin(y + a)| <= 1``), raised by 1e-9 of its size (far above
    the rounding of either)."""
    if cs.use_grid:
        top = cs.grid_z.max()
    else:
        tc = cs.terrain_constants
        top = 1.0 + abs(tc[1]) + abs(tc[2]) + abs(tc[4]) + abs(tc[5])
    return top + 1e-9 * (1.0 + abs(top))


@njit(cache=True)
def terrain_tables(cs: CompiledScenario) -> tuple[np.ndarray, np.ndarray]:
    """The terrain constants and peaks in the forms ``terrain_h`` reads: a..g, cos(a), sin(a), the
    baseline's cap (:func:`baseline_cap`); peaks x, y, h, 1/xs, 1/ys (multiplications in the hot loop)."""
    tc = cs.terrain_constants
    consts = np.empty(10)
    consts[:7] = tc
    consts[7] = math.cos(tc[0])
    consts[8] = math.sin(tc[0])
    consts[9] = baseline_cap(cs)
    pinv = cs.peaks.copy()
    for q in range(pinv.shape[0]):
        pinv[q, 3] = 1.0 / pinv[q, 3]
        pinv[q, 4] = 1.0 / pinv[q, 4]
    return consts, pinv


#: Cells per axis of the terrain upper-bound table (:func:`terrain_bounds`): 128 x 128 cells of 8 bytes
#: (128 KiB, in L2 cache), built once per CompiledScenario in about 6 ms; 64 cells prove 2 % fewer
#: samples clear (75 % instead of 77 % of the fleet env's samples on paper-three).
BOUND_CELLS = 128
#: A bound table that proves nothing (every lookup falls outside it).
_NO_BOUNDS = (np.full((1, 1), np.inf), np.array([0.0, 0.0, 1.0, 1.0]))


@njit(cache=True)
def terrain_bounds(
    cs: CompiledScenario, consts: np.ndarray, pinv: np.ndarray, cells: int
) -> tuple[np.ndarray, np.ndarray]:
    """An upper bound of the terrain height (as ``terrain_h`` computes it) on each cell of a
    ``cells x cells`` grid over the check box's x-y extent: ``(bounds (cells, cells) [j, i] for the
    cell of y index j, x index i, frame (4,) = x0, y0, cells / width, cells / height)``, read by
    :func:`terrain_clear`.

    Per cell (widened by 1e-6 of its size, so that a point rounded into a neighbour cell is still
    covered): the baseline's value at the centre plus its Lipschitz bound over the half-extents
    ``|b| hx + (1 + |e|) hy + (|c d| + |f g|) sqrt(hx^2 + hy^2)``, capped by its largest value
    ``1 + |b| + |c| + |e| + |f|`` (analytic), or the largest node of the grid cells the cell
    touches (bilinear heights are convex combinations of their nodes); plus, per peak of positive
    height, ``h exp(-e_min)`` with ``e_min`` the peak's exponent at the cell point nearest to it;
    combined like the terrain (max or sum), plus a margin of 1e-9 of the largest possible height
    (far above float rounding), so that ``top > bound`` proves ``height < top``."""
    x0 = cs.check_box[0, 0]
    x1 = cs.check_box[0, 1]
    y0 = cs.check_box[1, 0]
    y1 = cs.check_box[1, 1]
    wx = (x1 - x0) / cells
    wy = (y1 - y0) / cells
    tc = cs.terrain_constants
    gz = cs.grid_z
    gext = cs.grid_extent
    gny, gnx = gz.shape
    if cs.use_grid:
        base_max = np.abs(gz).max()
    else:
        base_max = 1.0 + abs(tc[1]) + abs(tc[2]) + abs(tc[4]) + abs(tc[5])
    peak_sum = 0.0
    for q in range(pinv.shape[0]):
        peak_sum += abs(pinv[q, 2])
    margin = 1e-9 * (1.0 + base_max + peak_sum)
    lip_x = abs(tc[1])
    lip_y = 1.0 + abs(tc[4])
    lip_r = abs(tc[2] * tc[3]) + abs(tc[5] * tc[6])
    bounds = np.empty((cells, cells))
    for j in range(cells):
        ya = y0 + j * wy - 1e-6 * wy
        yb = y0 + (j + 1) * wy + 1e-6 * wy
        for i in range(cells):
            xa = x0 + i * wx - 1e-6 * wx
            xb = x0 + (i + 1) * wx + 1e-6 * wx
            if cs.use_grid:
                fa = min(max((xa - gext[0]) / (gext[1] - gext[0]) * (gnx - 1), 0.0), gnx - 1.0)
                fb = min(max((xb - gext[0]) / (gext[1] - gext[0]) * (gnx - 1), 0.0), gnx - 1.0)
                ga = min(max((ya - gext[2]) / (gext[3] - gext[2]) * (gny - 1), 0.0), gny - 1.0)
                gb = min(max((yb - gext[2]) / (gext[3] - gext[2]) * (gny - 1), 0.0), gny - 1.0)
                ia = min(int(fa), gnx - 2)
                ib = min(int(fb), gnx - 2) + 1
                ja = min(int(ga), gny - 2)
                jb = min(int(gb), gny - 2) + 1
                b1 = gz[ja : jb + 1, ia : ib + 1].max()
            else:
                hx = 0.5 * (xb - xa)
                hy = 0.5 * (yb - ya)
                z1 = terrain_base(xa + hx, ya + hy, consts, False, gz, gext)
                b1 = min(z1 + lip_x * hx + lip_y * hy + lip_r * math.sqrt(hx * hx + hy * hy), base_max)
            z2 = 0.0
            for q in range(pinv.shape[0]):
                h = pinv[q, 2]
                if h <= 0.0:  # a dip only lowers the terrain
                    continue
                px = pinv[q, 0]
                py = pinv[q, 1]
                u = max(xa - px, 0.0, px - xb) * abs(pinv[q, 3])
                v = max(ya - py, 0.0, py - yb) * abs(pinv[q, 4])
                z2 += h * math.exp(-(u * u + v * v))
            b = (b1 if b1 > z2 else z2) if cs.combine_max else b1 + z2
            bounds[j, i] = b + margin
    frame = np.array([x0, y0, cells / (x1 - x0), cells / (y1 - y0)])
    return bounds, frame


@njit(cache=True)
def terrain_args(cs: CompiledScenario) -> tuple[np.ndarray, float, bool, bool, np.ndarray, np.ndarray]:
    """What :func:`sample_terms` reads of ``cs``, in its order after the samples: (check_box,
    min_clearance, combine_max, use_grid, grid_z, grid_extent)."""
    return cs.check_box, cs.min_clearance, cs.combine_max, cs.use_grid, cs.grid_z, cs.grid_extent


@njit(cache=True)
def building_args(
    cs: CompiledScenario,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What :func:`building_terms` reads of ``cs``, in its order after the samples: (bgrid_frame,
    bgrid_n, bgrid_start, bgrid_ids, bgrid_top, bldg_box, bldg_edges, bldg_start)."""
    return (
        cs.bgrid_frame, cs.bgrid_n, cs.bgrid_start, cs.bgrid_ids, cs.bgrid_top, cs.bldg_box, cs.bldg_edges,
        cs.bldg_start,
    )  # fmt: skip


@njit(cache=True)
def _fleet_range(
    lo: int,
    hi: int,
    C: np.ndarray,
    cs: CompiledScenario,
    active: np.ndarray,
    tables: Tables,
    S: np.ndarray,
    length: np.ndarray,
    height: np.ndarray,
    curve: np.ndarray,
    viol: np.ndarray,
    depth: np.ndarray,
    pair_viol: np.ndarray,
    pair_depth: np.ndarray,
    max_climb: np.ndarray,
    max_turn: np.ndarray,
) -> None:
    """Every raw quantity (cost.raw_numpy) of fleets ``lo`` to ``hi`` - 1, on one set of work
    arrays (:func:`fleet_work`): the stages above, in the reference's order. An inactive UAV
    (``active[p, u]`` False) is sampled but scored nothing (its outputs stay 0). ``S`` (pop, n_uav,
    n, 3) receives the samples, or is empty (0, n_uav, n, 3) when the caller keeps none: each
    fleet's are then written into the work array (no store of pop x n x 3 floats).

    Reference counts: every array the stages read is taken out of ``cs``, ``tables`` and the work
    tuples here, once per chunk, and each stage is passed the arrays it reads one by one. An
    inlined stage that takes the CompiledScenario or a tuple of arrays increments and decrements
    the reference count of every array in it (an atomic call each) on every path, where LLVM's
    reference-count pruning cannot pair them across the stage's loops: 439 calls per paper-single
    path when the stages took them so, 19.6 % of the kernel's time by ``perf``; 72 now
    (``scripts/refcounts.py``, tests/test_kernel_refcounts.py)."""
    consts, pinv, bounds, frame, shortcuts = tables
    work = fleet_work(cs, C.shape[1])
    arcw, seg, ts, hid, hfr, seen, pos, flags, idx, hx, hy, hz, ht, sw, fs = work
    w0r, w1r, w2r, w3r, dxs, dys, dzs, cum, cpre, chord, tj = arcw
    x0s, y0s, z0s, exs, eys, ezs, dds, rs, ns, steep, cw, sharp, hhs, tas = sw
    first, spans = cs.dense_first, cs.dense_spans
    box, min_clear, combine_max, use_grid, gz, gext = terrain_args(cs)
    radars, nofly, leg_eps = cs.radars, cs.nofly, cs.leg_eps
    tan_climb, climb_lim, cos_turn, turn_lim = cs.tan_climb_max, cs.climb_max, cs.cos_theta_max, cs.theta_max
    bfr, bgn, bstart, bids, btop, bbox, bedges, bestart = building_args(cs)
    synchronous, speed_ratio, safe = cs.synchronous, cs.speed_ratio, cs.safe_separation
    nb = bbox.shape[0]
    U = C.shape[1]
    keep = S.shape[0] > 0
    T = S if keep else fs.reshape((1,) + fs.shape)  # where the samples go: S[p], else the work array
    for p in range(lo, hi):
        q = p if keep else 0
        for u in range(U):
            Su = T[q, u]
            arc_length_samples(C[p, u], first, spans, w0r, w1r, w2r, w3r, dxs, dys, dzs, cum, cpre, chord, tj, Su)
            if not active[p, u]:
                continue
            zvar, tbad, tdepth, obad, odepth = sample_terms(
                Su, box, min_clear, combine_max, use_grid, gz, gext, consts, pinv, bounds, frame, idx, hx, hy, hz, ht
            )
            height[p, u] = zvar
            viol[p, u, TERRAIN] = tbad
            depth[p, u, TERRAIN] = tdepth
            viol[p, u, OUT_OF_MAP] = obad
            depth[p, u, OUT_OF_MAP] = odepth
            seg_u = seg[u]
            L, rbad, rdepth, nbad, ndepth, cbad, cdepth, cmax = segment_terms(
                Su, radars, nofly, tan_climb[u], climb_lim[u], leg_eps, seg_u,
                x0s, y0s, z0s, exs, eys, ezs, dds, rs, ns, steep, hhs, tas,
            )  # fmt: skip
            length[p, u] = L
            viol[p, u, RADAR] = rbad
            depth[p, u, RADAR] = rdepth
            viol[p, u, NOFLY] = nbad
            depth[p, u, NOFLY] = ndepth
            viol[p, u, CLIMB] = cbad
            depth[p, u, CLIMB] = cdepth
            max_climb[p, u] = cmax
            if nb:
                bbad, bdepth = building_terms(
                    Su, bfr, bgn, bstart, bids, btop, bbox, bedges, bestart, ts, hid, hfr, seen
                )
                viol[p, u, BUILDING] = bbad
                depth[p, u, BUILDING] = bdepth
            cv, turn_bad, turn_depth, tmax = turn_terms(
                seg_u, cos_turn[u], turn_lim[u], leg_eps, exs, eys, ezs, cw, sharp
            )
            curve[p, u] = cv
            viol[p, u, TURN] = turn_bad
            depth[p, u, TURN] = turn_depth
            max_turn[p, u] = tmax
        if U >= 2:
            Sp = T[q]
            clock_positions(Sp, length[p], seg, synchronous, speed_ratio, active[p], tj, pos)
            separation_terms(pos, safe, active[p], pair_viol[p], pair_depth[p], flags, shortcuts)


@njit(cache=True)
def fleet_serial(
    C: np.ndarray,
    cs: CompiledScenario,
    active: np.ndarray,
    tables: Tables,
    S: np.ndarray,
    length: np.ndarray,
    height: np.ndarray,
    curve: np.ndarray,
    viol: np.ndarray,
    depth: np.ndarray,
    pair_viol: np.ndarray,
    pair_depth: np.ndarray,
    max_climb: np.ndarray,
    max_turn: np.ndarray,
) -> None:
    _fleet_range(
        0,
        C.shape[0],
        C,
        cs,
        active,
        tables,
        S,
        length,
        height,
        curve,
        viol,
        depth,
        pair_viol,
        pair_depth,
        max_climb,
        max_turn,
    )


#: Chunks of fleets per numba thread in :func:`fleet_parallel` (the work queue balances them: a
#: chunk of costly fleets on one thread does not leave the other idle for long).
CHUNKS_PER_THREAD = 4


@njit(cache=True, parallel=True)
def fleet_parallel(
    C: np.ndarray,
    cs: CompiledScenario,
    active: np.ndarray,
    tables: Tables,
    S: np.ndarray,
    length: np.ndarray,
    height: np.ndarray,
    curve: np.ndarray,
    viol: np.ndarray,
    depth: np.ndarray,
    pair_viol: np.ndarray,
    pair_depth: np.ndarray,
    max_climb: np.ndarray,
    max_turn: np.ndarray,
    nchunk: int,
) -> None:
    """:func:`fleet_serial` on ``nchunk`` chunks of fleets in parallel (``raw_numba`` gives
    ``CHUNKS_PER_THREAD`` per numba thread; an argument, since ``numba.get_num_threads`` inside a
    kernel would keep numba from caching it)."""
    P = C.shape[0]
    for c in prange(nchunk):  # each chunk its own work arrays: threads must not share them
        _fleet_range(
            c * P // nchunk,
            (c + 1) * P // nchunk,
            C,
            cs,
            active,
            tables,
            S,
            length,
            height,
            curve,
            viol,
            depth,
            pair_viol,
            pair_depth,
            max_climb,
            max_turn,
        )


@njit(cache=True)
def world_segments(
    cs: CompiledScenario, A: np.ndarray, B: np.ndarray, resolution: float, limits: bool, uav: int, flags: np.ndarray
) -> None:
    """Flags (N, n_categories) of the straight segments A -> B (N, 3) by the kernel's own tests
    (what ``World.segments_free`` computes; ``resolution`` <= 0: terrain at the ends only; the
    climb limit of UAV ``uav``)."""
    consts, pinv = terrain_tables(cs)
    tan2 = cs.tan_climb_max[uav] * cs.tan_climb_max[uav]
    nb = cs.bldg_box.shape[0]
    ts = np.empty(cs.bldg_max_edges + 2)
    hid = np.empty(nb, dtype=np.int64)
    hfr = np.empty(nb)
    seen = np.full(nb, -1, dtype=np.int64)
    for i in range(A.shape[0]):
        x0, y0, z0 = A[i, 0], A[i, 1], A[i, 2]
        dx, dy, dz = B[i, 0] - x0, B[i, 1] - y0, B[i, 2] - z0
        dd = dx * dx + dy * dy + dz * dz
        xlo, xhi = min(x0, x0 + dx), max(x0, x0 + dx)
        ylo, yhi = min(y0, y0 + dy), max(y0, y0 + dy)
        zlo = min(z0, z0 + dz)
        flags[i, RADAR] = seg_radars(x0, y0, z0, dx, dy, dz, dd, xlo, xhi, ylo, yhi, zlo, cs.radars)[0]
        flags[i, NOFLY] = seg_noflys(x0, y0, z0, dx, dy, dz, xlo, xhi, ylo, yhi, zlo, cs.nofly)[0]
        if nb:
            flags[i, BUILDING] = seg_buildings(
                A, B, i, i + 1, cs.bgrid_frame, cs.bgrid_n, cs.bgrid_start, cs.bgrid_ids, cs.bgrid_top,
                cs.bldg_box, cs.bldg_edges, cs.bldg_start, ts, hid, hfr, seen,
            )[0]  # fmt: skip
        flags[i, OUT_OF_MAP] = (
            box_out(x0, y0, z0, cs.check_box) > 0.0 or box_out(B[i, 0], B[i, 1], B[i, 2], cs.check_box) > 0.0
        )
        k = int(math.ceil(math.sqrt(dd) / resolution)) if resolution > 0.0 else 1
        k = max(k, 1)
        bad = False
        for j in range(k + 1):
            t = j / k
            x, y, z = x0 + t * dx, y0 + t * dy, z0 + t * dz
            if j == k:
                x, y, z = B[i, 0], B[i, 1], B[i, 2]
            h = terrain_h(x, y, consts, pinv, cs.combine_max, cs.use_grid, cs.grid_z, cs.grid_extent)
            if cs.min_clearance - (z - h) > 0.0:
                bad = True
                break
        flags[i, TERRAIN] = bad
        if limits and math.sqrt(dd) > cs.leg_eps:
            flags[i, CLIMB] = dz * dz > tan2 * (dx * dx + dy * dy)


#: The per-scenario tables of the kernel (terrain constants, peaks, bound table) by id of the
#: CompiledScenario: ``[scenario, tables, samples scored so far]`` (each entry holds its scenario,
#: so an id is not reused while cached).
_TABLES: dict[int, list] = {}
_TABLES_MAX = 32
#: The bound table is built once a scenario has scored this many samples (about 4 times the
#: terrain evaluations the table costs), so short-lived scenarios (``randomize=True`` envs: a new
#: scenario per episode) never pay for it; until then every sample's height is computed.
BOUND_AFTER_SAMPLES = 4 * BOUND_CELLS * BOUND_CELLS


def kernel_tables(cs: CompiledScenario, n_samples: int = 0) -> Tables:
    """``(consts, pinv, bounds, frame, shortcuts)`` of ``cs`` (:func:`terrain_tables`,
    :func:`terrain_bounds`, shortcuts on) for a call scoring ``n_samples`` samples, cached (the last
    ``_TABLES_MAX`` scenarios). Until the scenario has scored ``BOUND_AFTER_SAMPLES`` samples,
    ``bounds`` proves nothing (every sample's height computed)."""
    hit = _TABLES.get(id(cs))
    if hit is None or hit[0] is not cs:
        consts, pinv = terrain_tables(cs)
        if len(_TABLES) >= _TABLES_MAX:
            _TABLES.pop(next(iter(_TABLES)), None)
        hit = _TABLES[id(cs)] = [cs, (consts, pinv, *_NO_BOUNDS, True), 0]
    tables = hit[1]
    if hit[2] < BOUND_AFTER_SAMPLES:
        hit[2] += n_samples
        if hit[2] >= BOUND_AFTER_SAMPLES:
            consts, pinv = tables[0], tables[1]
            tables = hit[1] = (consts, pinv, *terrain_bounds(cs, consts, pinv, BOUND_CELLS), True)
    return tables


def exact_tables(cs: CompiledScenario) -> Tables:
    """The tables of ``cs`` with every shortcut off (a bound table that proves nothing, so every
    sample's terrain height is computed; an infinite baseline cap, so the baseline always is; no
    separation prefilter): the reference the shortcuts are tested against bit for bit
    (tests/test_kernel_prefilters.py)."""
    consts, pinv = kernel_tables(cs)[:2]
    consts = consts.copy()
    consts[9] = np.inf
    return consts, pinv, *_NO_BOUNDS, False


def raw_numba(
    cs: CompiledScenario,
    C: np.ndarray,
    active: np.ndarray | None = None,
    prefilter: bool = True,
    samples: bool = True,
) -> tuple[RawTerms, np.ndarray | None]:
    """The raw per-UAV quantities (:class:`~uavplan_env.cost.raw.RawTerms`) and the arc-length samples
    of control points ``C`` (pop, n_uav, n_control, 3), from the fused numba kernel; ``active``
    (pop, n_uav) bool or None (all): an inactive UAV's quantities are 0 and it is in no pair.
    ``prefilter=False`` turns the exact-by-proof shortcuts off (:func:`exact_tables`), for tests:
    the results are bit-identical either way. ``samples=False``: the samples are not kept (None
    instead of them; a cost call that returns none saves their memory traffic, 2.4 KB per path)."""
    P, U = C.shape[:2]
    out = RawTerms.empty(P, U)
    S = np.empty((P if samples else 0, U, cs.n_samples, 3))
    if not prefilter:  # one grid cell holding every building: each segment box-tests them all
        cs = cs._replace(**building_grid(cs.bldg_box, 1))
    args = (
        np.ascontiguousarray(C),
        cs,
        np.ones((P, U), dtype=np.bool_) if active is None else np.ascontiguousarray(active, dtype=np.bool_),
        kernel_tables(cs, P * U * cs.n_samples) if prefilter else exact_tables(cs),
        S,
        out.length,
        out.height,
        out.curve,
        out.viol,
        out.depth,
        out.pair_viol,
        out.pair_depth,
        out.max_climb,
        out.max_turn,
    )
    if P * U >= PARALLEL_MIN_PATHS and numba.get_num_threads() > 1:
        with _PARALLEL_LOCK:  # the fork-safe workqueue layer must not be entered concurrently
            fleet_parallel(*args, min(P, CHUNKS_PER_THREAD * numba.get_num_threads()))
    else:
        fleet_serial(*args)
    return out, S if samples else None
