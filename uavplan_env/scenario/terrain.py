"""Ground height of the planning world, evaluated on arrays of any shape.

Analytic terrain (the paper's baseline, with the square root as the paper writes it)::

    Z1(x, y) = sin(y + a) + b sin(x) + c cos(d sqrt(x^2 + y^2)) + e cos(y) + f sin(g sqrt(x^2 + y^2))

plus Gaussian peaks ``Z2(x, y) = sum_i h_i exp(-((x - x_i)/xs_i)^2 - ((y - y_i)/ys_i)^2)``,
combined as ``max(Z1, Z2)`` (``combine = "max"``, the public template's choice, default) or
``Z1 + Z2`` (``combine = "sum"``).

A user height grid (:class:`HeightGrid`) replaces the baseline ``Z1`` by
bilinear interpolation of the grid (edge values outside its extent); the peaks, if any, are still
combined with it the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from tokenize import TokenError
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from uavplan_env.scenario.fields import (
    LIMITS,
    MAX_ABS,
    ScenarioError,
    as_range,
    check_regular_file,
    field_error,
    is_sequence,
    readonly,
)

if TYPE_CHECKING:  # the scenario builds its terrain; the terrain only reads its fields
    from uavplan_env.scenario.spec import Scenario

__all__ = ["HeightGrid", "Terrain", "baseline_height", "bilinear", "ground_height", "peaks_height"]


@dataclass(frozen=True, eq=False)
class HeightGrid:
    """A user height map: ``z[j, i]`` is the ground height at ``(x_i, y_j)``.

    ``z`` is (ny, nx) with ny, nx >= 2, the grid nodes spanning ``extent = (x0, x1, y0, y1)``
    evenly (x_i = x0 + i*(x1-x0)/(nx-1)). Heights between nodes are bilinear; outside the extent
    the edge value is used. ``source`` is the .npy path it came from (or None).
    """

    z: np.ndarray
    extent: tuple[float, float, float, float]
    source: str | None = None

    def __post_init__(self) -> None:
        ext = self.extent  # the cheap checks first: the extent, then the file's kind, size and header
        if not is_sequence(ext) or len(ext) != 4:
            raise field_error(
                "terrain.grid_extent",
                f"expected [x0, x1, y0, y1], got {type(ext).__name__}",
                "four numbers, x0 < x1, y0 < y1",
            )
        z = self.z
        if isinstance(z, (str, Path)):
            z = _read_grid(str(z))
            if self.source is None:
                object.__setattr__(self, "source", str(self.z))
        z = np.asarray(z)
        if z.ndim != 2 or min(z.shape) < 2 or z.dtype.kind not in "iuf":
            raise field_error(
                "height_grid",
                f"expected a 2-D numeric array of at least 2x2, got shape {z.shape} dtype {z.dtype}",
                "a (ny, nx) float array, ny, nx >= 2",
            )
        if z.size > LIMITS["grid_cells"]:
            raise field_error(
                "height_grid",
                f"{z.shape[0]} x {z.shape[1]} nodes",
                f"at most {LIMITS['grid_cells']} nodes (LIMITS['grid_cells'])",
            )
        if not np.all(np.isfinite(z)):
            raise field_error("height_grid", "contains a non-finite height", "finite heights")
        if float(np.abs(z).max()) > MAX_ABS:
            raise field_error(
                "height_grid",
                f"a height is too large ({float(np.abs(z).max()):.3g})",
                f"heights of magnitude <= {MAX_ABS:g}",
            )
        object.__setattr__(self, "z", readonly(z))
        x0, x1 = as_range("terrain.grid_extent[x]", ext[:2])
        y0, y1 = as_range("terrain.grid_extent[y]", ext[2:])
        object.__setattr__(self, "extent", (x0, x1, y0, y1))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, HeightGrid) and self.extent == other.extent and np.array_equal(self.z, other.z)

    def __hash__(self) -> int:
        return hash((self.extent, self.z.shape, self.z.tobytes()))


def _read_grid(path: str) -> np.ndarray:
    """A 2-D numeric array from the .npy file ``path``: a regular file within ``LIMITS["grid_bytes"]``,
    its shape and dtype read from the header (and capped) before the data; never unpickled."""
    check_regular_file("height_grid", path, LIMITS["grid_bytes"])
    allowed = "a readable .npy file of a 2-D numeric array"
    # what went wrong, by stage: numpy's own messages quote the file's bytes, which we do not echo
    stage = "is not a .npy file (no NumPy magic string at its start)"
    try:
        with open(path, "rb") as fh:
            version = np.lib.format.read_magic(fh)
            fmt = np.lib.format
            read_header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            stage = f"has a damaged .npy header (format version {version[0]}.{version[1]})"
            shape, _, dtype = read_header(fh)  # the header only
            stage = f"holds shape {shape} dtype {dtype}, but its data is damaged or cut short"
            if len(shape) != 2 or dtype.kind not in "iuf" or int(np.prod(shape)) > LIMITS["grid_cells"]:
                raise field_error(
                    "height_grid",
                    f"{path!r} holds shape {shape} dtype {dtype}",
                    f"{allowed}, at most {LIMITS['grid_cells']} nodes (LIMITS['grid_cells'])",
                )
            fh.seek(0)
            return np.load(fh, allow_pickle=False)
    except ScenarioError:
        raise
    except OSError as exc:
        raise field_error(
            "height_grid", f"cannot read {path!r}: {exc.strerror or type(exc).__name__}", allowed
        ) from None
    except (ValueError, EOFError, SyntaxError, TypeError, TokenError):  # numpy parses the header with ast
        raise field_error("height_grid", f"{path!r} {stage}", allowed) from None


def baseline_height(x: ArrayLike, y: ArrayLike, constants: Sequence[float] | np.ndarray) -> np.ndarray:
    """The paper's sin/cos baseline ``Z1`` at ``(x, y)`` (broadcast arrays); constants = (a..g)."""
    a, b, c, d, e, f, g = constants
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    r = np.sqrt(x * x + y * y)
    return np.sin(y + a) + b * np.sin(x) + c * np.cos(d * r) + e * np.cos(y) + f * np.sin(g * r)


def peaks_height(x: ArrayLike, y: ArrayLike, peaks: np.ndarray) -> np.ndarray:
    """Sum of Gaussian peaks ``Z2`` at ``(x, y)``; ``peaks`` is (n, 5): x_i, y_i, h_i, xs_i, ys_i."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    out = np.zeros(np.broadcast_shapes(x.shape, y.shape))
    for px, py, h, sx, sy in peaks:  # loop over the (few) peaks, not over points
        u = (x - px) / sx
        v = (y - py) / sy
        out += h * np.exp(-(u * u) - (v * v))
    return out


def bilinear(x: ArrayLike, y: ArrayLike, grid: HeightGrid) -> np.ndarray:
    """Bilinear interpolation of ``grid.z`` at ``(x, y)`` (broadcast arrays), clamped to the extent."""
    return _bilinear(x, y, grid.z, grid.extent)


def _bilinear(x: ArrayLike, y: ArrayLike, z: np.ndarray, extent: Sequence[float] | np.ndarray) -> np.ndarray:
    x0, x1, y0, y1 = extent
    ny, nx = z.shape
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    fx = np.clip((x - x0) / (x1 - x0) * (nx - 1), 0.0, nx - 1)
    fy = np.clip((y - y0) / (y1 - y0) * (ny - 1), 0.0, ny - 1)
    i = np.minimum(fx.astype(np.intp), nx - 2)
    j = np.minimum(fy.astype(np.intp), ny - 2)
    tx = fx - i
    ty = fy - j
    z00 = z[j, i]
    z01 = z[j, i + 1]
    z10 = z[j + 1, i]
    z11 = z[j + 1, i + 1]
    return (z00 * (1 - tx) + z01 * tx) * (1 - ty) + (z10 * (1 - tx) + z11 * tx) * ty


def ground_height(
    x: ArrayLike,
    y: ArrayLike,
    constants: Sequence[float] | np.ndarray,
    peaks: np.ndarray,
    combine: str,
    grid_z: np.ndarray | None = None,
    grid_extent: Sequence[float] | np.ndarray | None = None,
) -> np.ndarray:
    """Ground height from raw terrain data (what :class:`Terrain` and the compiled scenario hold):
    the grid (``grid_z`` (ny, nx) over ``grid_extent``) or the analytic baseline, combined with the
    peaks (n, 5) by ``combine`` ("max" | "sum")."""
    if grid_z is not None and grid_extent is None:
        raise ValueError("grid_extent: required with grid_z; allowed: [x0, x1, y0, y1]")
    z1 = (
        _bilinear(x, y, grid_z, grid_extent)
        if grid_z is not None and grid_extent is not None
        else baseline_height(x, y, constants)
    )
    if peaks.shape[0] == 0:
        return z1
    z2 = peaks_height(x, y, peaks)
    return np.maximum(z1, z2) if combine == "max" else z1 + z2


class Terrain:
    """Ground height ``height(x, y)`` of a scenario (or of explicit parameters).

    Parameters: ``constants`` (a..g), ``peaks`` (n, 5) array, ``combine`` ("max" | "sum"),
    ``grid`` (optional HeightGrid replacing the analytic baseline).
    """

    def __init__(
        self,
        constants: Sequence[float] = (1.0,) * 7,
        peaks: ArrayLike | None = None,
        combine: str = "max",
        grid: HeightGrid | None = None,
    ) -> None:
        if combine not in ("max", "sum"):
            raise ValueError(f"combine: got {combine!r}; allowed: 'max' | 'sum'")
        self.constants = tuple(float(c) for c in constants)
        self.peaks = np.zeros((0, 5)) if peaks is None else np.asarray(peaks, dtype=np.float64).reshape(-1, 5)
        self.combine = combine
        self.grid = grid

    @classmethod
    def from_scenario(cls, sc: Scenario) -> Terrain:
        return cls(sc.terrain_constants, sc.peaks, sc.terrain_combine, sc.height_grid)

    def base(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """The baseline: the grid if there is one, else the analytic sin/cos surface."""
        if self.grid is not None:
            return bilinear(x, y, self.grid)
        return baseline_height(x, y, self.constants)

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Ground height at ``(x, y)``: any broadcastable shapes, world units -> float64 array."""
        g = self.grid
        return ground_height(
            x, y, self.constants, self.peaks, self.combine, None if g is None else g.z, None if g is None else g.extent
        )

    __call__ = height
