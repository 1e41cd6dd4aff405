"""FleetVectorEnv copy for copy against the PettingZoo fleet env, its autoreset, masks and errors."""

from __future__ import annotations

import numpy as np
import pytest

from uavplan_env import multi_uav_v0
from uavplan_env.envs.config import EnvConfigError
from uavplan_env.envs.fleet_vector import FleetVectorEnv

K = 4
N = 3


def _compare(kwargs: dict, steps: int, one_shot: bool = False, max_cycles: int | None = None, seed: int = 0) -> None:
    """Step N PettingZoo envs and one FleetVectorEnv(N) with the same random actions; all outputs agree."""
    vec = FleetVectorEnv(N, one_shot=one_shot, max_cycles=max_cycles, n_waypoints=K, **kwargs)
    pzs = [
        multi_uav_v0.parallel_env(one_shot=one_shot, max_cycles=max_cycles, n_waypoints=K, **kwargs) for _ in range(N)
    ]
    agents = vec.possible_agents
    vobs, _ = vec.reset(seed=seed)
    pobs = [p.reset(seed=seed + i)[0] for i, p in enumerate(pzs)]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        for i in range(N):
            for a in agents:
                np.testing.assert_array_equal(vobs[a][i], pobs[i][a])
        np.testing.assert_array_equal(vec.state()[1], pzs[1].state())
        act = rng.uniform(-1.3, 1.3, (N, len(agents), *vec.action_shape))  # beyond [-1, 1]: clipped alike
        vobs, vrew, vterm, vtrunc, vinfo = vec.step({a: act[:, j] for j, a in enumerate(agents)})
        for i, p in enumerate(pzs):
            o, r, te, tr, inf = p.step({a: act[i, j] for j, a in enumerate(agents)})
            for a in agents:
                assert vrew[a][i] == r[a]
                assert vterm[a][i] == te[a] and vtrunc[a][i] == tr[a]
                assert set(vinfo[a]) - {"final_obs"} == set(inf[a])
                for key, want in inf[a].items():
                    if isinstance(want, dict):
                        assert {t: x[i] for t, x in vinfo[a][key].items()} == want
                    else:
                        np.testing.assert_array_equal(vinfo[a][key][i], want)
                if te[a] or tr[a]:
                    np.testing.assert_array_equal(vinfo[a]["final_obs"][i], o[a])
            if not p.agents:  # ended: SameStep reset the vector copy already
                pobs[i] = p.reset()[0]
            else:
                pobs[i] = o


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"info": "rich"}, {"team_reward": True, "agent_id": True}, {"teammate_radius": 30.0}, {"randomize": True}],
)
def test_sequential_matches_the_pettingzoo_env_copy_for_copy(kwargs):
    _compare(kwargs, steps=2 * K + 2)


def test_one_shot_matches_copy_for_copy():
    _compare({"agent_id": True}, steps=3, one_shot=True)
    _compare({"randomize": True, "difficulty": "medium"}, steps=3, one_shot=True)


def test_randomize_gives_each_copy_its_own_scenario_per_reset():
    vec = FleetVectorEnv(3, n_waypoints=K, randomize=True, one_shot=True)
    vec.reset(seed=4)
    first = vec.scenarios
    assert len({s.starts.tobytes() for s in first}) == 3  # three copies, three procedural scenarios
    vec.step(np.zeros((3, vec.n_uav, 3 * K)))  # SameStep: every copy ended and drew a new one
    assert all(a.starts.tobytes() != b.starts.tobytes() for a, b in zip(first, vec.scenarios, strict=True))
    with pytest.raises(AttributeError, match="each copy plays its own scenario; use scenarios"):
        _ = vec.scenario
    assert FleetVectorEnv(2, n_waypoints=K).scenarios[0].name == "paper-three"


def test_max_cycles_truncates_like_the_pettingzoo_env():
    _compare({}, steps=7, max_cycles=3)


def test_fleet_return_is_minus_the_fleet_cost_in_every_copy():
    vec = FleetVectorEnv(5, n_waypoints=K, team_reward=True)
    vec.reset(seed=1)
    rng = np.random.default_rng(1)
    ret = np.zeros(5)
    for _ in range(K):
        _, rew, term, _, info = vec.step(rng.uniform(-1, 1, (5, vec.n_uav, 3)))
        ret += sum(rew[a] for a in vec.possible_agents)
    assert term["uav_0"].all()
    np.testing.assert_allclose(ret, -info["uav_0"]["fleet_cost"], rtol=1e-12)
    # team reward: every agent of a copy gets the same reward
    np.testing.assert_array_equal(rew["uav_0"], rew["uav_2"])


def test_disabled_autoreset_needs_a_masked_reset():
    vec = FleetVectorEnv(2, one_shot=True, n_waypoints=K, autoreset_mode="Disabled")
    vec.reset(seed=0)
    act = np.zeros((2, vec.n_uav, 3 * K))
    _, _, term, _, info = vec.step(act)
    assert term["uav_0"].all() and "final_obs" not in info["uav_0"]
    with pytest.raises(RuntimeError, match=r"copies \[0, 1\] have ended"):
        vec.step(act)
    vec.reset(options={"reset_mask": np.array([True, False])})
    with pytest.raises(RuntimeError, match=r"copies \[1\] have ended"):
        vec.step(act)
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.array([1, 0])})


def test_arguments_and_actions_are_checked():
    with pytest.raises(EnvConfigError, match=r"num_envs must be an int in \[1, 65536\]"):
        FleetVectorEnv(0)
    with pytest.raises(EnvConfigError, match="autoreset_mode must be one of"):
        FleetVectorEnv(2, autoreset_mode="NextStep")
    with pytest.raises(TypeError, match="unexpected keyword argument 'colour'"):
        FleetVectorEnv(2, colour=1)
    vec = FleetVectorEnv(2, n_waypoints=K)
    vec.reset()
    with pytest.raises(ValueError, match=r"missing \['uav_2'\]"):
        vec.step({"uav_0": np.zeros((2, 3)), "uav_1": np.zeros((2, 3))})
    with pytest.raises(ValueError, match=r"must have shape \(2, 3, 3\)"):
        vec.step(np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="NaN or infinite"):
        vec.step(np.full((2, 3, 3), np.nan))


def test_sb3_vec_env_form_is_the_batched_env_per_uav_and_trains_ppo():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from baselines.rl.supersuit_fleet import FleetSB3VecEnv

    venv = FleetSB3VecEnv(2, {"n_waypoints": K})
    ref = FleetVectorEnv(2, n_waypoints=K)
    assert venv.num_envs == 2 * ref.n_uav
    obs = venv.reset()
    ref.reset()
    rng = np.random.default_rng(0)
    ret = np.zeros(venv.num_envs)
    for _ in range(K):
        np.testing.assert_array_equal(obs, ref._obs.reshape(venv.num_envs, -1))
        act = rng.uniform(-1, 1, (venv.num_envs, 3)).astype(np.float32)
        obs, rew, dones, infos = venv.step(act)
        _, r, _, _, info = ref.step_arrays(act.reshape(2, ref.n_uav, 3).astype(np.float64))
        np.testing.assert_array_equal(rew, r.reshape(-1).astype(np.float32))
        ret += r.reshape(-1)
    assert dones.all() and all("terminal_observation" in i and not i["TimeLimit.truncated"] for i in infos)
    # sub-env i * M + j is UAV j of copy i: the UAV returns of a copy sum to minus its fleet cost
    np.testing.assert_allclose(ret.reshape(2, -1).sum(axis=1), -info["fleet_cost"][:, 0], rtol=1e-12)
    assert infos[1]["fleet_cost"] == info["fleet_cost"][0, 1]
    model = PPO("MlpPolicy", VecMonitor(venv), n_steps=8, batch_size=24, n_epochs=1, seed=0)
    model.learn(48)


def test_the_batched_env_is_exported_lazily_and_needs_no_pettingzoo():
    import subprocess
    import sys

    code = (
        "import sys, uavplan_env as ue; assert 'uavplan_env.envs.fleet_vector' not in sys.modules; "
        "ue.FleetVectorEnv(2).reset(); assert 'pettingzoo' not in sys.modules and 'torch' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_step_arrays_without_infos_steps_the_same():
    a, b = (FleetVectorEnv(N, n_waypoints=K, fleet_size=(2, 3)) for _ in range(2))
    a.reset(seed=5)
    b.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(K + 1):  # through an autoreset
        act = rng.uniform(-1, 1, (N, a.n_uav, 3))
        full = a.step_arrays(act)
        bare = b.step_arrays(act, infos=False)
        for x, y in zip(full[:4], bare[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        assert set(bare[4]) == {"mask"} | ({"final_obs", "final_mask"} & set(full[4]))
        for key, v in bare[4].items():
            np.testing.assert_array_equal(v, full[4][key])
