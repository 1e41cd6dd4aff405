"""Rendering: RGB arrays and PNGs of scenarios and paths; the cached background."""

from __future__ import annotations

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.render import static as render


@pytest.mark.parametrize("view", ["3d", "top"])
def test_rgb_shape_and_paths_change_pixels(view):
    sc = ue.load_scenario("paper-three")
    W = ue.PlanningProblem(sc).straight_line()
    empty = render.render_rgb(sc, view=view, size=(320, 240))
    img = render.render_rgb(sc, W, view=view, size=(320, 240), positions=sc.starts)
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    assert (img != empty).any(axis=-1).sum() > 100  # the three paths are drawn
    # the background is cached: the same renderer is reused, and clearing the paths restores it
    again = render.render_rgb(sc, view=view, size=(320, 240))
    np.testing.assert_array_equal(again, empty)
    assert render._renderer(sc, view, (320, 240), 100) is render._renderer(sc, view, (320, 240), 100)


def test_save_png_and_top_view(tmp_path):
    sc = ue.load_scenario("paper-single")
    W = ue.PlanningProblem(sc).straight_line()
    p = render.save_png(sc, tmp_path / "a" / "p.png", [W, W + [0, 0, 5]], labels=["straight", "higher"])
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    top = render.render_top("paper-single", W, size=(200, 160))
    assert top.shape == (160, 200, 3)


def test_sampled_polylines_and_bad_paths():
    sc = ue.load_scenario("paper-single")
    line = np.linspace(sc.starts[0], sc.goals[0], 30)[None]  # (1, 30, 3) sampled: drawn as given
    assert render.render_rgb(sc, line, size=(160, 120)).shape == (120, 160, 3)
    with pytest.raises(ValueError, match="paths"):
        render.render_rgb(sc, np.zeros((2, 2)), size=(160, 120))
    with pytest.raises(ValueError, match="view"):
        render.render_rgb(sc, view="side")


def test_terrain_mesh_cached():
    sc = ue.load_scenario("paper-single")
    X, Y, Z = render.terrain_mesh(sc, 40)
    assert render.terrain_mesh(sc, 40)[2] is Z
    np.testing.assert_allclose(Z, ue.Terrain.from_scenario(sc)(X, Y))


# ---------------------------------------------------------------------- the fleet in time (GIF)


def test_fleet_positions_constant_speed_and_synchronous_by_hand():
    sc = ue.load_scenario("paper-three")
    # UAV 0 flies 30 units along x, UAV 1 10 units along y, UAV 2 stands still for 0 units... (a 2-point line)
    S = np.zeros((3, 4, 3))
    S[0, :, 0] = [0, 10, 20, 30]
    S[1, :, 1] = [0, 5, 5, 10]  # a repeated sample: zero-length segment
    S[2] += [50, 50, 20]
    S[2, :, 2] = [20, 24, 28, 32]
    P = render.fleet_positions(sc, S, [0.0, 5.0, 15.0, 40.0])  # speed 1, constant speed: hover at the goal
    np.testing.assert_allclose(P[:, 0, 0], [0, 5, 15, 30])
    np.testing.assert_allclose(P[:, 1, 1], [0, 5, 10, 10])
    np.testing.assert_allclose(P[:, 2, 2], [20, 25, 32, 32])
    fast = render.fleet_positions(sc.replace(speed=2.0), S, [5.0])
    np.testing.assert_allclose(fast[0, :, :], [[10, 0, 0], [0, 10, 0], [50, 50, 30]])
    sync = render.fleet_positions(sc.replace(timing="synchronous"), S, [15.0, 30.0])  # T = 30: all arrive at T
    np.testing.assert_allclose(sync[:, 0, 0], [15, 30])
    np.testing.assert_allclose(sync[:, 1, 1], [5, 10])
    np.testing.assert_allclose(sync[:, 2, 2], [26, 32])


def _gif_frames(path):
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
    return frames, durations


def test_animate_fleet_frames_move_and_length_matches_flight_time(tmp_path):
    import math

    sc = ue.load_scenario("paper-three")
    W = ue.PlanningProblem(sc).straight_line()
    anim = render.animate_fleet(sc, W, tmp_path / "fleet.gif", fps=5, time_scale=40.0, size=(320, 280))
    # the flight time from the cost model's own sampled paths
    S = ue.PathCost(sc)(W[None], return_samples=True).samples[0]
    T = np.linalg.norm(np.diff(S, axis=1), axis=-1).sum(axis=1).max() / sc.speed
    assert anim.flight_time == pytest.approx(T)
    assert anim.frames == math.ceil(T * 5 / 40.0) + 1  # documented frame count
    frames, durations = _gif_frames(anim.path)
    assert len(frames) == anim.frames and frames[0].shape == (280, 320, 3)
    assert durations == [200] * anim.frames  # 1/fps each: the GIF plays at 5 fps
    assert sum(durations) / 1000 == pytest.approx(T / 40.0, abs=2 / 5)  # ~ T / time_scale seconds
    changed = [(a != b).any(axis=-1).sum() for a, b in zip(frames, frames[1:])]
    assert min(changed) > 20  # every frame moves the fleet


def test_animate_fleet_default_length_and_bad_arguments(tmp_path):
    sc = ue.load_scenario("paper-single")
    W = ue.PlanningProblem(sc).straight_line()
    anim = render.animate_fleet(sc, W, tmp_path / "one.gif", fps=4, seconds=2.0, size=(200, 180))
    assert anim.frames == 2 * 4 + 1 and anim.time_scale == pytest.approx(anim.flight_time / 2.0)
    with pytest.raises(ValueError, match="fps.*allowed: one of"):
        render.animate_fleet(sc, W, tmp_path / "x.gif", fps=3)
    with pytest.raises(ValueError, match="time_scale"):
        render.animate_fleet(sc, W, tmp_path / "x.gif", time_scale=0.0)
    with pytest.raises(ValueError, match="time_scale.*at most 2000 frames"):
        render.animate_fleet(sc, W, tmp_path / "x.gif", fps=50, time_scale=0.01)
    with pytest.raises(ValueError, match="waypoints"):
        render.animate_fleet(sc, W[:, :3], tmp_path / "x.gif")
    assert not (tmp_path / "x.gif").exists()


def test_animate_fleet_shows_a_separation_conflict(tmp_path):
    # two UAVs flying head-on along the same line meet in the middle: the conflict fill (red) appears
    sc = ue.Scenario(
        starts=[[10, 50, 40], [90, 50, 40]], goals=[[90, 52, 40], [10, 52, 40]], n_waypoints=3, safe_separation=8.0
    )
    W = np.stack([np.linspace(s, g, 5)[1:-1] for s, g in zip(sc.starts, sc.goals)])
    anim = render.animate_fleet(sc, W, tmp_path / "c.gif", fps=10, seconds=2.0, size=(320, 280))
    frames, _ = _gif_frames(anim.path)
    red = [(f == (255, 0, 0)).all(axis=-1).sum() for f in frames]  # render.CONFLICT_COLOUR, exactly
    mid = anim.frames // 2
    assert red[mid] > red[0] + 50  # the meeting frame has the filled red circles; the first does not


# ---------------------------------------------------------------------- interactive HTML (plotly)


def test_save_html_is_self_contained_with_the_scene(tmp_path):
    import json
    import re
    import shutil
    import subprocess

    pytest.importorskip("plotly")
    from uavplan_env.render.html import save_html

    sc = ue.load_scenario("paper-three")
    W = ue.PlanningProblem(sc).straight_line()
    path = save_html(sc, tmp_path / "plan.html", [W, W + [0, 0, 5]], labels=["straight", "higher"])
    text = path.read_text()
    assert text.lstrip().lower().startswith(("<!doctype html>", "<html")) and 'class="plotly-graph-div"' in text
    assert not re.search(r"<script[^>]*\bsrc=", text)  # plotly.js is embedded, nothing fetched
    call = re.search(r'Plotly\.newPlot\(\s*"[^"]+",\s*(\[.*?\]),\s*\{', text, re.S)
    traces = json.loads(call.group(1))
    kinds = [t["type"] for t in traces]
    # terrain + 3 radar domes + 3 no-fly cylinders; starts, goals, 2 fleets x 3 UAVs of lines
    assert kinds.count("surface") == 1 + len(sc.radars) + len(sc.nofly)
    lines = [t for t in traces if t["type"] == "scatter3d" and t.get("mode") == "lines"]
    assert len(lines) == 2 * sc.n_uav and lines[0]["name"] == "straight: UAV 1"
    browser = next(filter(None, (shutil.which(b) for b in ("/usr/bin/chromium", "chromium", "chromium-browser"))), None)
    if browser is None:
        return  # no browser here: the structure is the test
    dom = subprocess.run(
        [
            browser,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-dev-shm-usage",
            "--virtual-time-budget=5000",
            "--dump-dom",
            path.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    ).stdout
    # plotly ran in the browser: it built its SVG layers, the WebGL scene and one legend entry per trace shown
    assert 'class="main-svg"' in dom and "gl-container" in dom
    legend = re.findall(r'data-unformatted="([^"]+)"', dom)
    assert "straight: UAV 1" in legend and "higher: UAV 3" in legend and "goal" in legend


@pytest.mark.parametrize("view", ["3d", "top"])
def test_a_fleet_picture_labels_every_uav_and_every_path(view):
    sc = ue.load_scenario("paper-three")
    W = ue.PlanningProblem(sc).decode(np.zeros((1, ue.PlanningProblem(sc).dim)))[0]
    r = render.Renderer(sc, view=view)
    r.draw([W, W + 1.0], labels=["straight", "plan"])
    texts = [t.get_text() for t in r.ax.get_legend().get_texts()]
    assert texts == ["start", "goal", "straight", "plan", "UAV 1", "UAV 2", "UAV 3"]
    single = ue.load_scenario("paper-single")
    r1 = render.Renderer(single, view=view)
    r1.draw([np.zeros((1, single.n_waypoints, 3)) + 20.0], labels=["plan"])
    assert [t.get_text() for t in r1.ax.get_legend().get_texts()] == ["start", "goal", "plan"]


def test_a_planner_picture_draws_the_scored_polyline_and_the_fit_each_with_its_cost():
    """plan.py's pictures of a planner: the polyline (the path scored, sampled as flown) and the
    waypoint fit are both drawn, each labelled with its own cost and verdict, and the title gives both."""
    from types import SimpleNamespace

    from baselines.plan import picture_contents

    sc = ue.load_scenario("paper-single")
    cost = ue.PathCost(sc)
    poly = [np.array([sc.starts[0], [50.0, 20.0, 60.0], sc.goals[0]])]
    final = cost.score_polylines(poly)
    W = ue.PlanningProblem(sc).decode(np.full((1, ue.PlanningProblem(sc).dim), 0.3))[0]
    fit = cost(W[None])
    planned = SimpleNamespace(polylines=poly, fit_cost=fit)
    straight = ue.PlanningProblem(sc).decode(np.zeros((1, ue.PlanningProblem(sc).dim)))[0]
    title, paths, labels, gif_title = picture_contents("rrtstar", sc, straight, W, final, planned)
    assert f"polyline {final.total[0]:.1f}" in title and f"waypoint fit {fit.total[0]:.1f}" in title
    assert labels[1].startswith("rrtstar waypoint fit: ") and f"{fit.total[0]:.1f}" in labels[1]
    assert labels[2].startswith("rrtstar polyline: ") and f"{final.total[0]:.1f}" in labels[2]
    drawn = render.as_fleets(sc, paths, None)[2]  # what the picture draws for the polyline
    np.testing.assert_allclose(drawn, cost.score_polylines(poly, return_samples=True).samples[0])
    assert np.allclose(drawn[0, 0], sc.starts[0]) and np.allclose(drawn[0, -1], sc.goals[0])
    assert f"{fit.total[0]:.1f}" in gif_title and "waypoint fit" in gif_title
