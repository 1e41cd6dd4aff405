"""Bad input at the edges: one clear error naming the field or argument, never a traceback.

Library side (scenario files, fleets, procedural parameters) and CLI side (``uavplan plan``,
``bench``, ``train``/``evaluate`` argument validation: exit code 2, one line naming the argument).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import uavplan_env as ue

# ---------------------------------------------------------------------- scenario files


def _toml_text() -> str:
    return "[map]\nx = [0, 100]\ny = [0, 100]\nz = [0, 100]\n[[uav]]\nstart = [0, 0, 10]\ngoal = [100, 100, 70]\n"


@pytest.mark.parametrize("raw, what", [
    (b"\xff", "not UTF-8"),
    (b"name = \"caf\xe9\"\n", "not UTF-8"),                      # Latin-1, not UTF-8
    (b"\xff\xfe" + _toml_text().encode("utf-16-le"), "UTF-16"),  # UTF-16 LE with its byte-order mark
    (_toml_text().encode("utf-16"), "UTF-16"),                  # the codec's own BOM
])
def test_non_utf8_scenario_file_names_the_file(tmp_path, raw, what):
    path = tmp_path / "bad.toml"
    path.write_bytes(raw)
    with pytest.raises(ue.ScenarioError, match=what) as info:
        ue.load_scenario(path)
    assert str(path) in str(info.value) and "allowed: a UTF-8 TOML file" in str(info.value)


def test_utf8_scenario_file_still_loads(tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text('name = "café"\n' + _toml_text(), encoding="utf-8")
    assert ue.load_scenario(path).name == "café"


def test_goal_equal_to_start_is_rejected():
    with pytest.raises(ue.ScenarioError, match=r"goals\[0\] \(TOML uav\[0\]\.goal\).*from its start"):
        ue.Scenario(starts=[[10, 10, 30]], goals=[[10, 10, 30]])
    # 1 % of the [0, 100]^3 diagonal is 1.73: 1.5 away is still too close, 2 away is a trip
    with pytest.raises(ue.ScenarioError, match=r"uav\[0\]\.goal.*1 % of the map diagonal = 1\.73"):
        ue.Scenario(starts=[[10, 10, 30]], goals=[[11.5, 10, 30]])
    assert ue.Scenario(starts=[[10, 10, 30]], goals=[[12, 10, 30]]).n_uav == 1


def test_goal_equal_to_start_names_the_uav_in_a_fleet():
    sc = ue.load_scenario("paper-three")
    goals = np.array(sc.goals)
    goals[2] = sc.starts[2]
    with pytest.raises(ue.ScenarioError, match=r"goals\[2\] \(TOML uav\[2\]\.goal\)"):
        sc.replace(goals=goals)


def test_start_under_the_terrain_says_below():
    sc = ue.load_scenario("paper-single")
    ground = float(ue.Terrain.from_scenario(sc).height(0.0, 0.0))
    with pytest.raises(ue.ScenarioError) as info:
        sc.replace(starts=[[0.0, 0.0, max(ground - 25.0, 0.0)]])
    msg = str(info.value)
    assert "starts[0]" in msg and "uav[0].start" in msg and "is below the terrain (clearance -" in msg
    assert "< min_clearance 3)" in msg and "above the terrain" not in msg.split(";")[0]
    # 1 unit above the ground is above it, but under the 3-unit clearance
    with pytest.raises(ue.ScenarioError, match=r"too close to the terrain \(clearance 1 < min_clearance 3\)"):
        sc.replace(starts=[[0.0, 0.0, ground + 1.0]])


# ---------------------------------------------------------------------- procedural parameters


@pytest.mark.parametrize("kwargs, name, allowed", [
    (dict(safe_separation=float("nan")), "safe_separation", "allowed: [0"),
    (dict(safe_separation=-1.0), "safe_separation", "allowed: [0"),
    (dict(n_waypoints=1), "n_waypoints", "allowed: an integer in [2, 200]"),
    (dict(n_waypoints=2.5), "n_waypoints", "allowed: an integer"),
    (dict(n_samples=3), "n_samples", "allowed: an integer in [4, "),
    (dict(max_tries=0), "max_tries", "allowed: an integer >= 1"),
    (dict(safe_separation=1e6), "safe_separation", "allowed: safe_separation <= 132.2 for n_uav = 2"),
])
def test_random_scenario_bad_parameters_are_named_up_front(kwargs, name, allowed):
    t0 = time.perf_counter()
    with pytest.raises(ValueError) as info:
        ue.random_scenario(0, "hard", 2, **kwargs)
    assert time.perf_counter() - t0 < 1.0            # refused before any draw (was 17 s for 1e6)
    msg = str(info.value)
    assert msg.startswith("random_scenario: ") and name in msg and allowed in msg
    assert "draws" not in msg


def test_max_separation_is_a_necessary_bound():
    from uavplan_env.procedural import max_separation

    assert max_separation(1) == float("inf")
    assert ue.random_scenario(0, "hard", 1, safe_separation=1e6).n_uav == 1     # no pair to separate
    # two points at opposite corners of the 10 x 90 x 99 slab are its diagonal apart
    assert max_separation(2) == pytest.approx(np.sqrt(10**2 + 90**2 + 99**2) - 2.0)
    limits = [max_separation(n) for n in range(2, 9)]
    assert all(a >= b for a, b in zip(limits, limits[1:]))                      # more UAVs, less room
    # the limit is necessary, not sufficient: a separation well inside it still draws
    sc = ue.random_scenario(3, "easy", 3, safe_separation=20.0)
    assert sc.safe_separation == 20.0
