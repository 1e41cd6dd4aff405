"""An interactive 3-D view of a scenario and its paths: one self-contained HTML file (plotly).

``save_html(sc, path, paths=None, labels=None, title=None)`` writes a page a browser can rotate
and zoom: the terrain surface, radar hemispheres, no-fly cylinders, starts and goals, and the
paths (waypoints are smoothed by the scenario's B-spline, as in :mod:`uavplan_env.render`).
plotly.js is embedded in the file (about 5 MB), so it opens offline and needs no server.

plotly is an optional dependency: ``pip install 'uavplan[viz]'``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uavplan_env.render.static import UAV_COLOURS, PathsLike, as_fleets, terrain_mesh
from uavplan_env.scenario import Scenario, load_scenario

__all__ = ["figure", "save_html"]


def _plotly() -> Any:
    try:
        import plotly.graph_objects as go
    except ModuleNotFoundError:
        raise ModuleNotFoundError(
            "save_html needs plotly, an optional dependency: pip install 'uavplan[viz]'", name="plotly"
        ) from None
    return go


def figure(
    scenario: Scenario | str,
    paths: PathsLike = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
    resolution: int = 60,
) -> Any:
    """The plotly Figure of :func:`save_html` (``paths`` and ``labels`` as in ``render.save_png``)."""
    go = _plotly()
    sc = load_scenario(scenario)
    fleets = as_fleets(sc, paths, None)
    X, Y, Z = terrain_mesh(sc, resolution)
    traces = [
        go.Surface(x=X, y=Y, z=Z, colorscale="Earth", showscale=False, opacity=0.9, name="terrain", hoverinfo="x+y+z")
    ]
    u = np.linspace(0.0, 2.0 * np.pi, 36)
    v = np.linspace(0.0, np.pi / 2.0, 12)
    for i, (x, y, r) in enumerate(sc.radars):
        traces.append(
            go.Surface(
                x=x + r * np.outer(np.cos(u), np.cos(v)),
                y=y + r * np.outer(np.sin(u), np.cos(v)),
                z=r * np.outer(np.ones_like(u), np.sin(v)),
                opacity=0.25,
                showscale=False,
                colorscale=[[0, "#d62728"], [1, "#d62728"]],
                name=f"radar {i}",
                hovertext=f"radar {i}: R = {r:g}",
                hoverinfo="text",
            )
        )
    h = np.array([0.0, 1.0])
    for i, (x, y, r, H) in enumerate(sc.nofly):
        top = min(H, sc.z_range[1])
        traces.append(
            go.Surface(
                x=x + r * np.outer(np.cos(u), np.ones_like(h)),
                y=y + r * np.outer(np.sin(u), np.ones_like(h)),
                z=np.outer(np.ones_like(u), h * top),
                opacity=0.5,
                showscale=False,
                colorscale=[[0, "#404040"], [1, "#404040"]],
                name=f"no-fly {i}",
                hovertext=f"no-fly {i}: R = {r:g}, H = {H:g}",
                hoverinfo="text",
            )
        )
    if len(sc.buildings):
        traces.append(_buildings_mesh(go, sc))
    traces.append(
        go.Scatter3d(
            x=sc.starts[:, 0],
            y=sc.starts[:, 1],
            z=sc.starts[:, 2],
            mode="markers",
            name="start",
            marker=dict(size=5, color="#2ca02c"),
        )
    )
    traces.append(
        go.Scatter3d(
            x=sc.goals[:, 0],
            y=sc.goals[:, 1],
            z=sc.goals[:, 2],
            mode="markers",
            name="goal",
            marker=dict(size=6, color="#d62728", symbol="diamond"),
        )
    )
    dashes = ["solid", "dash", "dot", "dashdot"]
    for f, fleet in enumerate(fleets):
        label = labels[f] if labels is not None and f < len(labels) else f"paths {f}"
        for k, line in enumerate(fleet):
            traces.append(
                go.Scatter3d(
                    x=line[:, 0],
                    y=line[:, 1],
                    z=line[:, 2],
                    mode="lines",
                    name=f"{label}: UAV {k + 1}" if len(fleet) > 1 else label,
                    line=dict(
                        color=UAV_COLOURS[k % len(UAV_COLOURS)],
                        width=6 if f == len(fleets) - 1 else 3,
                        dash=dashes[f % len(dashes)],
                    ),
                )
            )
    fig = go.Figure(traces)
    fig.update_layout(
        title=title if title is not None else sc.name,
        margin=dict(l=0, r=0, t=40, b=0),
        scene=dict(
            xaxis=dict(range=list(sc.x_range), title="x"),
            yaxis=dict(range=list(sc.y_range), title="y"),
            zaxis=dict(range=list(sc.z_range), title="z"),
            aspectmode="manual",
            aspectratio=dict(x=1, y=1, z=0.6),
        ),
        legend=dict(itemsizing="constant"),
    )
    return fig


def _buildings_mesh(go: Any, sc: Scenario) -> Any:
    """The buildings as one Mesh3d: each wall two triangles from the lowest corner's ground
    (roof - height) to the roof, each roof the constrained Delaunay triangles of its footprint
    (shapely; courtyards left open)."""
    import shapely

    pts: list[tuple[float, float, float]] = []
    tri: list[tuple[int, int, int]] = []
    for rings, h, roof in zip(sc.buildings.footprints, sc.buildings.heights, sc.building_roofs, strict=True):
        base = float(roof - h)
        for r in rings:
            for (xa, ya), (xb, yb) in zip(r, np.roll(r, -1, axis=0), strict=True):
                k = len(pts)
                pts += [(xa, ya, base), (xb, yb, base), (xb, yb, roof), (xa, ya, roof)]
                tri += [(k, k + 1, k + 2), (k, k + 2, k + 3)]
        poly = shapely.Polygon(rings[0], holes=list(rings[1:]) or None)
        for t in shapely.get_parts(shapely.constrained_delaunay_triangles(poly)):
            k = len(pts)
            pts += [(x, y, roof) for x, y in np.asarray(t.exterior.coords)[:3]]
            tri.append((k, k + 1, k + 2))
    P, T = np.asarray(pts), np.asarray(tri)
    return go.Mesh3d(
        x=P[:, 0], y=P[:, 1], z=P[:, 2], i=T[:, 0], j=T[:, 1], k=T[:, 2],
        color="#8c8c8c", opacity=0.9, flatshading=True, name="buildings", hoverinfo="name",
    )  # fmt: skip


def save_html(
    scenario: Scenario | str,
    path: str | Path,
    paths: PathsLike = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Path:
    """Write the interactive 3-D view of ``scenario`` with ``paths`` to ``path`` (self-contained HTML)."""
    fig = figure(scenario, paths, labels, title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.write_html(path, include_plotlyjs=True, full_html=True)
    return path
