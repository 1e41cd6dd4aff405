"""Pictures of a scenario and its paths (matplotlib Agg, no pyplot state, no display needed).

* :func:`render_rgb` -> uint8 (H, W, 3): a 3-D view (``view="3d"``: terrain surface, radar
  domes, no-fly cylinders, starts/goals, paths) or the top-down contour map (``view="top"``).
* :func:`save_png` writes the same picture to a PNG file.
* :class:`Renderer` keeps one figure per (scenario, view, size) with the static background
  (terrain, threats, markers) drawn once; each frame only replaces the path artists, so an env
  can call it every step. :func:`render_rgb` reuses a small cache of renderers.

* :func:`animate_fleet` writes an animated GIF of the fleet flying its paths on the shared clock
  (:func:`fleet_positions`), with the separation circles and the time.
* :func:`uavplan_env.render.html.save_html` (plotly, the ``viz`` extra) writes an interactive
  3-D HTML page.

``paths``: waypoints ``(n_uav, n_waypoints, 3)`` (smoothed by the scenario's B-spline before
drawing), sampled polylines ``(n_uav, n_points, 3)`` (drawn as given; pass ``smooth=False``), or a
list of such arrays (several fleets, e.g. a straight reference and a plan). ``positions``:
optional (n_uav, 3) current UAV positions (drawn as dots).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, TypeAlias, cast

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from uavplan_env.scenario import Scenario, load_scenario
from uavplan_env.scenario.terrain import Terrain
from uavplan_env.world import spline

if TYPE_CHECKING:
    from mpl_toolkits.mplot3d import Axes3D

__all__ = [
    "GIF_FPS",
    "MAX_FRAMES",
    "Animation",
    "Renderer",
    "animate_fleet",
    "as_fleets",
    "fleet_positions",
    "render_rgb",
    "render_top",
    "save_png",
    "terrain_mesh",
]

UAV_COLOURS = ("#d62728", "#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 8
#: What ``paths`` accepts: one fleet (n_uav, n_points, 3), one polyline (n_points, 3), a list of
#: those, or an array (n_fleets, n_uav, n_points, 3); waypoint arrays are smoothed (:func:`as_fleets`).
PathsLike: TypeAlias = "ArrayLike | Sequence[ArrayLike] | None"


@lru_cache(maxsize=16)
def terrain_mesh(sc: Scenario, resolution: int = 80) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X, Y, Z) terrain grid of ``resolution`` x ``resolution`` over the map box (cached)."""
    x = np.linspace(*sc.x_range, resolution)
    y = np.linspace(*sc.y_range, resolution)
    X, Y = np.meshgrid(x, y)
    Z = Terrain.from_scenario(sc).height(X, Y)
    for a in (X, Y, Z):
        a.setflags(write=False)
    return X, Y, Z


def _shade(sc: Scenario, Z: np.ndarray) -> np.ndarray:
    """RGBA (ny, nx, 4) of the ground ``Z`` (a :func:`terrain_mesh` over the map) hill-shaded by
    matplotlib's ``LightSource`` (sun from the north-west, 45 degrees up), at its true cell sizes."""
    from matplotlib import colormaps
    from matplotlib.colors import LightSource

    ny, nx = Z.shape
    dx = (sc.x_range[1] - sc.x_range[0]) / max(nx - 1, 1)
    dy = (sc.y_range[1] - sc.y_range[0]) / max(ny - 1, 1)
    # rows run south to north here, LightSource assumes north first: shade the flipped grid
    rgba = LightSource(azdeg=315, altdeg=45).shade(
        Z[::-1], cmap=colormaps["gist_earth"], vert_exag=2.0, blend_mode="soft", dx=dx, dy=dy
    )
    return np.ascontiguousarray(rgba[::-1])


def as_fleets(sc: Scenario, paths: PathsLike, smooth: bool | None) -> list[np.ndarray]:
    """Normalise ``paths`` to a list of (n_uav, n_points, 3) sampled polylines."""
    if paths is None:
        return []
    items: list[Any]
    if isinstance(paths, np.ndarray) and paths.ndim == 4:
        items = list(paths)
    elif isinstance(paths, (list, tuple)):
        items = list(paths)
    else:
        items = [paths]
    out = []
    for item in items:
        p = np.asarray(item, dtype=np.float64)
        if p.ndim == 2:
            p = p[None]
        if p.ndim != 3 or p.shape[-1] != 3:
            raise ValueError(f"paths: expected (n_uav, n_points, 3) arrays, got shape {p.shape}")
        do_smooth = smooth if smooth is not None else (p.shape[0] == sc.n_uav and p.shape[1] == sc.n_waypoints)
        if do_smooth:
            if p.shape[:2] != (sc.n_uav, sc.n_waypoints):
                raise ValueError(f"paths: waypoints must be ({sc.n_uav}, {sc.n_waypoints}, 3), got {p.shape}")
            C = np.concatenate([sc.starts[:, None], p, sc.goals[:, None]], axis=1)
            p = spline.smooth(C, sc.n_samples)
        out.append(p)
    return out


def _building_shade(sc: Scenario) -> np.ndarray:
    """(n, 4) RGBA of each building: grey, darker the taller its roof (relative to the map's z span)."""
    from matplotlib import colormaps

    z0, z1 = sc.z_range
    rel = np.clip((sc.building_roofs - z0) / (z1 - z0), 0.0, 1.0)
    return np.asarray(colormaps["Greys"](0.35 + 0.5 * rel))


def _buildings_3d(ax: Any, sc: Scenario) -> None:
    """The buildings as prisms: walls from the lowest corner's ground (roof - height) to the roof,
    and the roof (outer rings; a courtyard's walls are drawn, its roof opening is not)."""
    if not len(sc.buildings):
        return
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    faces, colours = [], []
    shade = _building_shade(sc)
    for rings, h, roof, c in zip(sc.buildings.footprints, sc.buildings.heights, sc.building_roofs, shade, strict=True):
        base = roof - h
        for r in rings:
            nxt = np.roll(r, -1, axis=0)
            for (xa, ya), (xb, yb) in zip(r, nxt, strict=True):
                faces.append([(xa, ya, base), (xb, yb, base), (xb, yb, roof), (xa, ya, roof)])
                colours.append(c * [0.85, 0.85, 0.85, 1.0])
        faces.append([(x, y, roof) for x, y in rings[0]])
        colours.append(c)
    ax.add_collection3d(Poly3DCollection(faces, facecolors=colours, edgecolors="#303030", linewidths=0.2, zorder=4))


def _buildings_top(ax: Any, sc: Scenario) -> None:
    """The footprints, filled grey by roof height (courtyards left open)."""
    if not len(sc.buildings):
        return
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    for rings, c in zip(sc.buildings.footprints, _building_shade(sc), strict=True):
        verts = np.concatenate([np.vstack([r, r[:1]]) for r in rings])
        codes = np.concatenate(
            [[MplPath.MOVETO] + [MplPath.LINETO] * (len(r) - 1) + [MplPath.CLOSEPOLY] for r in rings]
        )
        ax.add_patch(PathPatch(MplPath(verts, codes), facecolor=c, edgecolor="#202020", linewidth=0.4, zorder=3))


class Renderer:
    """A cached figure of one scenario: static background once, paths per frame.

    ``Renderer(sc, view="3d" | "top", size=(640, 480), dpi=100)``; ``rgb(paths=None,
    positions=None, title=None, labels=None) -> uint8 (H, W, 3)``; ``save(path, ...)``.
    """

    def __init__(
        self,
        scenario: Scenario | str,
        view: str = "3d",
        size: tuple[int, int] = (640, 480),
        dpi: int = 100,
        elev: float = 35.0,
        azim: float = -125.0,
    ) -> None:
        if view not in ("3d", "top"):
            raise ValueError(f"view: got {view!r}; allowed: '3d' | 'top'")
        self.scenario = load_scenario(scenario)
        self.view = view
        w, h = int(size[0]), int(size[1])
        if w < 64 or h < 64:
            raise ValueError(f"size: got {size}; allowed: width and height >= 64 pixels")
        self.fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self._dynamic: list[Any] = []
        if view == "3d":
            self.ax = self.fig.add_axes((0.0, 0.0, 1.0, 0.94), projection="3d", computed_zorder=False)
            self._draw_3d_background(elev, azim)
        else:
            self.ax = self.fig.add_axes((0.08, 0.07, 0.8, 0.85))
            self._draw_top_background()
        self.title_text = self.fig.suptitle("", fontsize=9)  # the figure title artist (animations update it)

    # ------------------------------------------------------------------ static background
    def _draw_3d_background(self, elev: float, azim: float) -> None:
        sc, ax = self.scenario, cast("Axes3D", self.ax)
        real = sc.height_grid is not None  # a raster or user grid: the real ground, shaded
        X, Y, Z = terrain_mesh(sc, 120 if real else 60)
        if real:
            ax.plot_surface(
                X, Y, Z, facecolors=_shade(sc, Z), linewidth=0, antialiased=False, rstride=1, cstride=1, shade=False
            )
        else:
            ax.plot_surface(
                X,
                Y,
                Z,
                cmap="terrain",
                linewidth=0,
                antialiased=False,
                alpha=0.85,
                rstride=1,
                cstride=1,
                vmin=min(0.0, Z.min()),
                vmax=max(Z.max(), 1.0) * 1.2,
            )
        u = np.linspace(0, 2 * np.pi, 24)
        z0 = max(0.0, sc.z_range[0])  # threats are drawn from the map's floor (a raster's is above sea level)
        for x, y, r in sc.radars:
            v = np.linspace(math.asin(min(1.0, z0 / r)), math.asin(min(1.0, sc.z_range[1] / r)), 8)  # inside the box
            ax.plot_wireframe(
                x + r * np.outer(np.cos(u), np.cos(v)),
                y + r * np.outer(np.sin(u), np.cos(v)),
                r * np.outer(np.ones_like(u), np.sin(v)),
                color="#d62728",
                alpha=0.4,
                linewidth=0.6,
            )
        hgt = np.linspace(0, 1, 2)
        for x, y, r, H in sc.nofly:
            top = min(H, sc.z_range[1])
            ax.plot_surface(
                x + r * np.outer(np.cos(u), np.ones_like(hgt)),
                y + r * np.outer(np.sin(u), np.ones_like(hgt)),
                np.outer(np.ones_like(u), z0 + hgt * max(top - z0, 0.0)),
                color="#7f7f7f",
                alpha=0.45,
                linewidth=0,
            )
        _buildings_3d(ax, sc)
        ax.scatter(*sc.starts.T, color="#2ca02c", s=30, marker="o", depthshade=False, label="start", zorder=9)
        ax.scatter(*sc.goals.T, color="#d62728", s=40, marker="*", depthshade=False, label="goal", zorder=9)
        ax.set_xlim(*sc.x_range)
        ax.set_ylim(*sc.y_range)
        ax.set_zlim(*sc.z_range)
        ax.set_xlabel("x", fontsize=8)
        ax.set_ylabel("y", fontsize=8)
        ax.set_zlabel("z", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.view_init(elev=elev, azim=azim)

    def _draw_top_background(self) -> None:
        sc, ax = self.scenario, self.ax
        if sc.height_grid is not None:  # a raster or user grid: the real ground, hill-shaded
            X, Y, Z = terrain_mesh(sc, 300)
            ax.imshow(_shade(sc, Z), origin="lower", extent=(*sc.x_range, *sc.y_range), interpolation="bilinear")
            ax.contour(X, Y, Z, levels=10, colors="k", linewidths=0.25, alpha=0.35)
            from matplotlib.cm import ScalarMappable
            from matplotlib.colors import Normalize

            cs: Any = ScalarMappable(Normalize(float(Z.min()), float(Z.max())), cmap="gist_earth")
        else:
            X, Y, Z = terrain_mesh(sc, 120)
            cs = ax.contourf(X, Y, Z, levels=20, cmap="terrain", vmin=min(0.0, Z.min()), vmax=max(Z.max(), 1.0) * 1.2)
            ax.contour(X, Y, Z, levels=10, colors="k", linewidths=0.3, alpha=0.4)
        cax = self.fig.add_axes((0.9, 0.07, 0.025, 0.85))
        self.fig.colorbar(cs, cax=cax).ax.tick_params(labelsize=7)
        from matplotlib.patches import Circle

        for x, y, r in sc.radars:
            ax.add_patch(Circle((x, y), r, fill=False, edgecolor="#d62728", linestyle="--", linewidth=1.0))
        for x, y, r, _ in sc.nofly:
            ax.add_patch(Circle((x, y), r, facecolor="#404040", alpha=0.7, edgecolor="k"))
        _buildings_top(ax, sc)
        ax.scatter(sc.starts[:, 0], sc.starts[:, 1], color="#2ca02c", s=30, zorder=5, label="start", clip_on=False)
        ax.scatter(
            sc.goals[:, 0], sc.goals[:, 1], color="#d62728", marker="*", s=60, zorder=5, label="goal", clip_on=False
        )
        ax.set_xlim(*sc.x_range)
        ax.set_ylim(*sc.y_range)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)

    # ------------------------------------------------------------------ per frame
    def _clear(self) -> None:
        for a in self._dynamic:
            a.remove()
        self._dynamic = []

    def draw(
        self,
        paths: PathsLike = None,
        positions: ArrayLike | None = None,
        title: str | None = None,
        labels: Sequence[str] | None = None,
        smooth: bool | None = None,
    ) -> None:
        """Replace the paths/positions of the previous frame with these (see module docstring)."""
        self._clear()
        fleets = as_fleets(self.scenario, paths, smooth)
        styles: list[Any] = ["-", "--", ":", "-."]
        n_uav = max((len(fleet) for fleet in fleets), default=0)
        for f, fleet in enumerate(fleets):
            for u, line in enumerate(fleet):
                colour = UAV_COLOURS[u % len(UAV_COLOURS)]
                lab = None
                if labels is not None and n_uav == 1 and f < len(labels):
                    lab = labels[f]
                kw: dict[str, Any] = dict(
                    color=colour,
                    linestyle=styles[f % len(styles)],
                    linewidth=1.8 if f == len(fleets) - 1 else 1.1,
                    label=lab,
                    zorder=10,
                )
                if self.view == "3d":
                    self._dynamic += self.ax.plot(line[:, 0], line[:, 1], line[:, 2], **kw)
                else:
                    self._dynamic += self.ax.plot(line[:, 0], line[:, 1], **kw)
        if positions is not None:
            pos = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
            cols = [UAV_COLOURS[u % len(UAV_COLOURS)] for u in range(len(pos))]
            if self.view == "3d":
                ax3 = cast("Axes3D", self.ax)
                self._dynamic.append(
                    ax3.scatter(pos[:, 0], pos[:, 1], pos[:, 2], color=cols, s=25, depthshade=False, zorder=11)
                )
            else:
                self._dynamic.append(self.ax.scatter(pos[:, 0], pos[:, 1], color=cols, s=25, zorder=7, edgecolors="k"))
        if labels is not None and fleets and n_uav > 1:
            # a fleet: one legend entry per path (its line style, in grey) and one per UAV (its colour)
            from matplotlib.lines import Line2D

            handles = self.ax.get_legend_handles_labels()[0]  # start, goal (the path lines carry no label)
            handles += [
                Line2D([], [], color="0.35", linestyle=styles[f % len(styles)], label=labels[f])
                for f in range(min(len(labels), len(fleets)))
            ] + [
                Line2D([], [], color=UAV_COLOURS[u % len(UAV_COLOURS)], linewidth=2.5, label=f"UAV {u + 1}")
                for u in range(n_uav)
            ]
            self._dynamic.append(self.ax.legend(handles=handles, loc="upper left", fontsize=7))
        elif labels is not None and fleets:
            self._dynamic.append(self.ax.legend(loc="upper left", fontsize=7))
        self.title_text.set_text(title if title is not None else self.scenario.name)

    def rgb(
        self,
        paths: PathsLike = None,
        positions: ArrayLike | None = None,
        title: str | None = None,
        labels: Sequence[str] | None = None,
        smooth: bool | None = None,
    ) -> np.ndarray:
        """uint8 (H, W, 3) picture of this frame."""
        self.draw(paths, positions, title, labels, smooth)
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def save(
        self,
        path: str | Path,
        paths: PathsLike = None,
        positions: ArrayLike | None = None,
        title: str | None = None,
        labels: Sequence[str] | None = None,
        smooth: bool | None = None,
    ) -> Path:
        """Write this frame as a PNG to ``path``."""
        self.draw(paths, positions, title, labels, smooth)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.fig.savefig(path, format="png")
        return path


def _renderer(sc: Scenario | str, view: str, size: tuple[int, int], dpi: int) -> Renderer:
    sc = load_scenario(sc)
    key = (sc, view, tuple(size), dpi)
    r = _CACHE.get(key)
    if r is None:
        r = Renderer(sc, view=view, size=size, dpi=dpi)
        _CACHE[key] = r
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return r


def render_rgb(
    sc: Scenario | str,
    paths: PathsLike = None,
    *,
    view: str = "3d",
    size: tuple[int, int] = (640, 480),
    dpi: int = 100,
    positions: ArrayLike | None = None,
    title: str | None = None,
    labels: Sequence[str] | None = None,
    smooth: bool | None = None,
) -> np.ndarray:
    """uint8 (H, W, 3) picture of scenario ``sc`` (a Scenario or a name) with ``paths``."""
    return _renderer(sc, view, size, dpi).rgb(paths, positions, title, labels, smooth)


def render_top(sc: Scenario | str, paths: PathsLike = None, **kw: Any) -> np.ndarray:
    """Top-down contour view: ``render_rgb(..., view="top")``."""
    return render_rgb(sc, paths, view="top", **kw)


def save_png(
    sc: Scenario | str,
    path: str | Path,
    paths: PathsLike = None,
    *,
    view: str = "3d",
    size: tuple[int, int] = (800, 600),
    dpi: int = 100,
    positions: ArrayLike | None = None,
    title: str | None = None,
    labels: Sequence[str] | None = None,
    smooth: bool | None = None,
) -> Path:
    """Write the picture of ``sc`` with ``paths`` to ``path`` (PNG); returns the path."""
    return _renderer(sc, view, size, dpi).save(path, paths, positions, title, labels, smooth)


# ---------------------------------------------------------------------- the fleet in time
#: Frame rates a GIF plays exactly: its frame delay is a whole number of 1/100 s, and browsers
#: slow delays under 2/100 s down to 1/10 s.
GIF_FPS = (1, 2, 4, 5, 10, 20, 25, 50)
#: Most frames an animation may have (animate_fleet refuses more; the CLI checks its flags against it).
MAX_FRAMES = 2000
#: Fill of a separation circle whose UAV is closer than safe_separation (3-D) to another one.
CONFLICT_COLOUR = "#ff0000"


class Animation(NamedTuple):
    """What :func:`animate_fleet` wrote: ``frames`` frames at ``fps`` showing flight times
    ``0, dt, 2 dt, ..., flight_time`` with ``dt = time_scale / fps``."""

    path: Path
    frames: int
    fps: int
    flight_time: float
    time_scale: float


def _cumulative_length(samples: np.ndarray) -> np.ndarray:
    """(n_uav, n_points) arc length from the start at each sample of the polylines (n_uav, n_points, 3)."""
    seg = np.linalg.norm(np.diff(samples, axis=1), axis=-1)
    return np.concatenate([np.zeros((samples.shape[0], 1)), np.cumsum(seg, axis=1)], axis=1)


def _arc_length_at(sc: Scenario, L: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(n_uav, n_times) arc length flown by each UAV (path lengths ``L``) at clock times ``t``."""
    if sc.timing == "synchronous":
        T = L.max() / sc.speed
        return L[:, None] * (np.clip(t[None] / T, 0.0, 1.0) if T > 0 else np.ones((1, len(t))))
    return np.minimum(sc.uav_setting("speed")[:, None] * t[None], L[:, None])


def fleet_positions(sc: Scenario, samples: np.ndarray, times: ArrayLike) -> np.ndarray:
    """(n_times, n_uav, 3) positions of the fleet at clock ``times`` (the cost model's timing).

    ``samples``: the sampled paths (n_uav, n_points, 3), e.g. ``PathCost(sc)(W[None],
    return_samples=True).samples[0]``. Every UAV flies its polyline at arc length ``s``:
    ``"constant-speed"``: ``s = min(v_u * t, L_u)`` with v_u the UAV's own speed
    (``Scenario.uav_setting("speed")``; an arrived UAV hovers at its goal);
    ``"synchronous"``: ``s = L_u * min(t / T, 1)`` with ``T = max_u L_u / speed`` (all arrive at T).
    """
    S = np.asarray(samples, dtype=np.float64)
    t = np.atleast_1d(np.asarray(times, dtype=np.float64))
    cum = _cumulative_length(S)
    s = _arc_length_at(sc, cum[:, -1], t)
    out = np.empty((len(t), S.shape[0], 3))
    for u in range(S.shape[0]):  # a few UAVs; each axis interpolated over all times at once
        for k in range(3):
            out[:, u, k] = np.interp(s[u], cum[u], S[u, :, k])
    return out


def animate_fleet(
    scenario: Scenario | str,
    waypoints: ArrayLike,
    path: str | Path,
    *,
    fps: int = 10,
    time_scale: float | None = None,
    seconds: float = 10.0,
    size: tuple[int, int] = (640, 560),
    dpi: int = 100,
    title: str | None = None,
) -> Animation:
    """Write an animated GIF of the fleet flying ``waypoints`` (n_uav, n_waypoints, 3) on the shared clock.

    Top view. Each frame shows every UAV's path (thin), the part flown so far (thick), its
    position, and a circle of radius ``safe_separation / 2`` around it: two circles overlap
    exactly when the UAVs are closer than ``safe_separation`` horizontally, and a circle is filled
    pure red (:data:`CONFLICT_COLOUR`) when its UAV is closer than ``safe_separation`` in 3-D to
    another (a separation conflict, what J_m penalises). The title gives the clock ``t``
    (flight-time units: map units / speed), each UAV's altitude and the closest pair. One UAV:
    no circles.

    Positions are those the cost model uses: the sampled paths of ``PathCost(sc)(W,
    return_samples=True)`` flown as in :func:`fleet_positions`.

    Timing: the flight lasts ``T = max_u L_u / v_u`` (``L_u``: arc length of UAV u's sampled
    path, ``v_u`` its speed; synchronous timing: ``max_u L_u / speed``). The GIF plays ``time_scale`` flight-time units per second (default ``T / seconds``,
    a ``seconds``-long GIF) at ``fps`` frames per second (one of :data:`GIF_FPS`, which GIF delays
    play exactly): ``frames = ceil(T * fps / time_scale) + 1``, frame k at ``t = min(k *
    time_scale / fps, T)`` (the last one at arrival), so the GIF lasts ``frames / fps`` seconds:
    ``T / time_scale`` rounded up to a whole frame, plus the arrival frame.
    """
    from matplotlib.colors import to_rgb
    from matplotlib.patches import Circle
    from PIL import Image

    from uavplan_env.cost import PathCost

    sc = load_scenario(scenario)
    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or int(fps) not in GIF_FPS:
        raise ValueError(f"fps: got {fps!r}; allowed: one of {GIF_FPS} (a GIF delay is a whole number of 1/100 s)")
    fps = int(fps)
    W = np.asarray(waypoints, dtype=np.float64)
    if W.shape != (sc.n_uav, sc.n_waypoints, 3):
        raise ValueError(f"waypoints: expected shape ({sc.n_uav}, {sc.n_waypoints}, 3), got {W.shape}")
    samples = PathCost(sc).smooth(W[None])[0]  # the paths the cost model flies
    cum = _cumulative_length(samples)
    speed = np.full(sc.n_uav, sc.speed) if sc.timing == "synchronous" else sc.uav_setting("speed")
    T = float((cum[:, -1] / speed).max())
    if time_scale is None:
        if (
            isinstance(seconds, bool)
            or not isinstance(seconds, (int, float))
            or not math.isfinite(seconds)
            or seconds <= 0
        ):
            raise ValueError(f"seconds: got {seconds!r}; allowed: a finite number > 0")
        time_scale = T / seconds if T > 0 else 1.0
    if (
        isinstance(time_scale, bool)
        or not isinstance(time_scale, (int, float, np.floating))
        or not math.isfinite(time_scale)
        or time_scale <= 0
    ):
        raise ValueError(f"time_scale: got {time_scale!r}; allowed: flight-time units per GIF second, finite > 0")
    n_frames = math.ceil(T * fps / time_scale - 1e-9) + 1  # (1e-9: T / (T / seconds) is not exact)
    if n_frames > MAX_FRAMES:
        raise ValueError(
            f"time_scale: {time_scale:g} at fps {fps} gives {n_frames} frames for a flight of {T:.4g}; "
            f"allowed: at most {MAX_FRAMES} frames (time_scale >= {T * fps / (MAX_FRAMES - 1):.4g})"
        )
    times = np.minimum(np.arange(n_frames) * (time_scale / fps), T)
    flown = _arc_length_at(sc, cum[:, -1], times)  # (n_uav, frames)
    pos = fleet_positions(sc, samples, times)  # (frames, n_uav, 3)

    # static background drawn once (terrain, threats, whole paths), then blitted under each frame
    r = Renderer(sc, view="top", size=size, dpi=dpi)  # its own figure: the cached ones stay untouched
    ax, half = r.ax, sc.safe_separation / 2.0
    colours = [UAV_COLOURS[u % len(UAV_COLOURS)] for u in range(sc.n_uav)]
    for u, line in enumerate(samples):
        ax.plot(line[:, 0], line[:, 1], color=colours[u], linewidth=0.8, alpha=0.5, zorder=8)
    r.title_text.set_text("")
    r.canvas.draw()
    background = r.canvas.copy_from_bbox(r.fig.bbox)
    trails = [ax.plot([], [], color=colours[u], linewidth=2.2, zorder=9)[0] for u in range(sc.n_uav)]
    dots = ax.scatter(pos[0, :, 0], pos[0, :, 1], color=colours, s=25, zorder=11, edgecolors="k")
    circles = (
        [Circle((0.0, 0.0), half, linewidth=1.2, zorder=10) for _ in range(sc.n_uav)]
        if sc.n_uav > 1 and half > 0
        else []
    )
    for c in circles:
        ax.add_patch(c)
    head = title if title is not None else sc.name
    images = []
    for k in range(n_frames):
        P = pos[k]
        d = np.linalg.norm(P[:, None] - P[None], axis=-1)
        d[np.diag_indices_from(d)] = np.inf
        conflict = d.min(axis=1) < sc.safe_separation
        close = ""
        if sc.n_uav > 1:
            i, j = np.unravel_index(np.argmin(d), d.shape)
            close = f"; closest pair {min(i, j) + 1}-{max(i, j) + 1}: {d[i, j]:.1f} (safe {sc.safe_separation:g})"
        alts = ", ".join(f"z{u + 1} {P[u, 2]:.0f}" for u in range(sc.n_uav))
        r.title_text.set_text(f"{head}\nt = {times[k]:.1f} / {T:.1f}; {alts}{close}")
        for u in range(sc.n_uav):
            m = int(np.searchsorted(cum[u], flown[u, k], side="right"))
            trail = np.vstack([samples[u, :m], P[u][None]])
            trails[u].set_data(trail[:, 0], trail[:, 1])
        for u, c in enumerate(circles):
            c.center = (P[u, 0], P[u, 1])
            c.set_facecolor(CONFLICT_COLOUR if conflict[u] else "none")
            c.set_edgecolor("k" if conflict[u] else colours[u])
        dots.set_offsets(P[:, :2])
        r.canvas.restore_region(background)
        for a in (*trails, *circles, dots, r.title_text):
            r.fig.draw_artist(a)
        images.append(Image.fromarray(np.asarray(r.canvas.buffer_rgba())[..., :3]))
    # one palette for every frame (no flicker, fast): the first frame's 240 main colours plus the
    # exact marker colours, so a conflict fill that first appears later keeps its colour
    first = images[0].quantize(colors=240, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    exact = [to_rgb(c) for c in (*UAV_COLOURS, CONFLICT_COLOUR, "#000000", "#ffffff")]
    palette = Image.new("P", (1, 1))
    main = first.getpalette()
    if main is None:
        raise RuntimeError("PIL quantize returned an image without a palette")
    palette.putpalette(main[: 240 * 3] + [round(255 * v) for c in exact for v in c])
    frames = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=1000 // fps, loop=0)
    return Animation(path, n_frames, fps, T, float(time_scale))
