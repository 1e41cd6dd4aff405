"""The compiled loop of :func:`uavplan_env.envs.fleet_obs.fleet_core` (imported on first use, so
importing the envs never imports numba); its docstring says what it computes."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def fleet_core_kernel(
    pos: np.ndarray,
    goals: np.ndarray,
    frac: np.ndarray,
    others: np.ndarray,
    pos_scale: np.ndarray,
    pos_offset: np.ndarray,
    inv_span: np.ndarray,
    lo: np.ndarray,
    cell: float,
    pad: float,
    max_ij: np.ndarray,
    nx: int,
    raster: np.ndarray,
    corner_offsets: np.ndarray,
    centre: int,
    threat_xy: np.ndarray,
    threat_r: np.ndarray,
    threat_rows: np.ndarray,
    threat_scale: np.ndarray,
    n_threats: int,
    low: np.ndarray,
    high: np.ndarray,
    out: np.ndarray,
) -> None:
    b, m = pos.shape[0], pos.shape[1]
    gg = corner_offsets.shape[0]
    nt = threat_rows.shape[0]
    take = min(nt, n_threats)
    size = out.shape[2]
    row = np.empty(size)
    clear = np.empty(nt)
    order = np.empty(nt, dtype=np.int64)
    for c in range(b):
        for u in range(m):
            px, py, pz = pos[c, u, 0], pos[c, u, 1], pos[c, u, 2]
            row[0] = px * pos_scale[0] + pos_offset[0]
            row[1] = py * pos_scale[1] + pos_offset[1]
            row[2] = pz * pos_scale[2] + pos_offset[2]
            row[3] = (goals[u, 0] - px) * inv_span[0]
            row[4] = (goals[u, 1] - py) * inv_span[1]
            row[5] = (goals[u, 2] - pz) * inv_span[2]
            row[6] = frac[c]
            # the bilinear weights of ObservationBuilder.terrain_heights (batched form)
            fx = (px - lo[0]) / cell + pad
            fy = (py - lo[1]) / cell + pad
            i = min(np.int64(fx), max_ij[0])
            j = min(np.int64(fy), max_ij[1])
            tx = fx - i
            ty = fy - j
            sx = 1.0 - tx
            sy = 1.0 - ty
            w0 = sx * sy
            w1 = tx * sy
            w2 = sx * ty
            w3 = tx * ty
            base = j * nx + i
            for q in range(gg):
                h = (
                    raster[base + corner_offsets[q, 0]] * w0
                    + raster[base + corner_offsets[q, 1]] * w1
                    + raster[base + corner_offsets[q, 2]] * w2
                    + raster[base + corner_offsets[q, 3]] * w3
                )
                row[8 + q] = (h - pz) * inv_span[2]
            row[7] = -row[8 + centre]
            col = 8 + gg
            if n_threats:
                for t in range(5 * n_threats):
                    row[col + t] = 0.0
                if nt:
                    for t in range(nt):
                        clear[t] = np.hypot(threat_xy[t, 0] - px, threat_xy[t, 1] - py) - threat_r[t]
                        order[t] = t
                    for t in range(1, nt):  # insertion sort: stable, like argsort(kind="stable")
                        k = order[t]
                        v = clear[k]
                        s = t - 1
                        while s >= 0 and clear[order[s]] > v:
                            order[s + 1] = order[s]
                            s -= 1
                        order[s + 1] = k
                    for t in range(take):
                        r = threat_rows[order[t]]
                        o = col + 5 * t
                        row[o] = (r[0] - px) * threat_scale[0]
                        row[o + 1] = (r[1] - py) * threat_scale[1]
                        row[o + 2] = (r[2] - pz) * threat_scale[2]
                        row[o + 3] = (r[3] - 0.0) * threat_scale[3]
                        row[o + 4] = (r[4] - 0.0) * threat_scale[4]
                col += 5 * n_threats
            for v in range(m - 1):
                q = others[u, v]
                row[col + 3 * v] = (pos[c, q, 0] - px) * inv_span[0]
                row[col + 3 * v + 1] = (pos[c, q, 1] - py) * inv_span[1]
                row[col + 3 * v + 2] = (pos[c, q, 2] - pz) * inv_span[2]
            for t in range(size):
                x = row[t]
                if t >= 7:
                    x = min(max(x, low[t]), high[t])
                out[c, u, t] = np.float32(x)
