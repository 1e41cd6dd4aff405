"""The field's own clients on our envs: TorchRL (vectorised GymEnv, PettingZooWrapper), BenchMARL
MAPPO/IPPO on the fleet task, RLlib multi-agent PPO with remote env runners.

Each part is skipped when its extra is not installed (``marl``: torchrl + BenchMARL; ``ray``).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

import uavplan_env as ue
from uavplan_env import multi_uav_v0

K = 4


# ----------------------------------------------------------------------------- TorchRL
IDS = ["uavplan/UAVPath-v0", "uavplan/UAVPathOneShot-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_torchrl_gym_env_specs(env_id):
    pytest.importorskip("torchrl")
    from torchrl.envs import GymEnv, check_env_specs

    env = GymEnv(env_id, n_waypoints=K)
    check_env_specs(env, seed=0)
    td = env.rollout(K)
    assert td["next", "done"][-1].all() and td.batch_size[0] == (1 if env_id.endswith("OneShot-v0") else K)
    assert float(td["next", "reward"].sum()) < 0  # returns are -cost


@pytest.mark.parametrize("env_id", IDS)
def test_torchrl_vectorised_gym_env(env_id):  # four spawned workers: ~10 s each id on an idle machine
    pytest.importorskip("torchrl")
    from torchrl.envs import GymEnv, check_env_specs

    # num_envs: gymnasium's AsyncVectorEnv under TorchRL, so the info must stack; its workers are
    # fresh processes that never imported uavplan_env: the "uavplan_env:" prefix imports it there
    env = GymEnv(f"uavplan_env:{env_id}", num_envs=4, n_waypoints=K)
    try:
        check_env_specs(env, seed=0)
        td = env.rollout(2 * K, break_when_any_done=False)
        assert td.batch_size == (4, 2 * K)
        for t in ue.TERMS:
            assert td["next", f"cost_{t}"].shape[:2] == (4, 2 * K)
        assert td["next", "waypoints"].shape == (4, 2 * K, K, 3)
        assert not td["next", "reason_code"].dtype.is_floating_point
    finally:
        env.close()


@pytest.mark.parametrize("one_shot", [False, True])
def test_torchrl_pettingzoo_wrapper_on_the_fleet(one_shot):
    pytest.importorskip("torchrl")
    from torchrl.envs import PettingZooWrapper, check_env_specs

    env = PettingZooWrapper(
        env=multi_uav_v0.parallel_env(n_waypoints=K, one_shot=one_shot),
        use_mask=False,
        categorical_actions=False,
        return_state=True,
        seed=0,
    )
    check_env_specs(env, seed=0)
    td = env.rollout(1 if one_shot else K)
    assert td["uav", "observation"].shape[-2] == 3 and "state" in td.keys()
    assert td["next", "done"][-1].all()


# ----------------------------------------------------------------------------- BenchMARL
def _benchmarl_smoke(algo, tmp_path, batched=True):
    pytest.importorskip("benchmarl")
    from baselines.rl.benchmarl_fleet import train_benchmarl

    rec = train_benchmarl(
        algo,
        frames=200,
        seed=0,
        out=tmp_path,
        env_kwargs={"n_waypoints": K},
        frames_per_batch=100,
        n_envs=2,
        minibatch_size=50,
        minibatch_iters=1,
        hidden=(16,),
        batched=batched,
    )
    assert rec["frames"] == 200
    assert rec["env_form"] == ("FleetTorchEnv" if batched else "PettingZooWrapper")
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["algo"] == algo and run["settings"]["gamma"] == 1.0
    # the greedy policy's path, flown again in our env and re-scored: return == -cost
    assert math.isfinite(run["policy_cost"]) and abs(run["gap"]) <= 1e-9 * run["policy_cost"]
    assert isinstance(run["policy_feasible"], bool)
    with open(tmp_path / "episodes.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 200 // K  # every finished training episode, with its raw fleet cost
    assert [int(r["env_steps"]) for r in rows][-1] == 200 and all(float(r["fleet_cost"]) > 0 for r in rows)


def test_benchmarl_mappo_smoke(tmp_path):
    _benchmarl_smoke("mappo", tmp_path)


def test_benchmarl_ippo_smoke(tmp_path):
    _benchmarl_smoke("ippo", tmp_path)


def test_benchmarl_mappo_smoke_on_the_pettingzoo_wrapper(tmp_path):
    _benchmarl_smoke("mappo", tmp_path, batched=False)


def test_benchmarl_vector_task_builds_the_batched_env():
    pytest.importorskip("benchmarl")
    from baselines.rl.benchmarl_fleet import UAVFleetVectorTask
    from uavplan_env.torchrl import FleetTorchEnv

    task = UAVFleetVectorTask.MULTI_UAV_PATH.get_task({"n_waypoints": K})
    env = task.get_env_fun(5, True, 0, "cpu")()
    assert isinstance(env, FleetTorchEnv) and env.batch_size == (5,) and task.max_steps(env) == K
    d = env.fleet.single_observation_spaces["uav_0"].shape[0]
    assert task.observation_spec(env)["uav", "observation"].shape == (3, d)
    assert task.state_spec(env)["state"].shape == (3 * d,)
    assert task.action_spec(env)["uav", "action"].shape == (3, 3)


def test_benchmarl_task_builds_our_fleet_through_torchrl():
    pytest.importorskip("benchmarl")
    from torchrl.envs import check_env_specs

    from baselines.rl.benchmarl_fleet import UAVFleetTask, task_for

    task = UAVFleetTask.MULTI_UAV_PATH_ONE_SHOT.get_task({"n_waypoints": K})
    env = task.get_env_fun(1, True, 0, "cpu")()
    check_env_specs(env, seed=0)
    assert task.max_steps(env) == 1 and task.group_map(env) == {"uav": ["uav_0", "uav_1", "uav_2"]}
    assert task.supports_continuous_actions() and not task.supports_discrete_actions()
    with pytest.raises(ValueError, match="fleet ids only"):
        task_for("uavplan/UAVPath-v0")


def test_cli_train_mappo_and_bad_multi_agent_arguments(tmp_path, capsys):
    pytest.importorskip("benchmarl")
    from baselines.cli import main

    with pytest.raises(SystemExit, match="trains the fleet ids"):
        main(["train", "--algo", "mappo", "--env", "uavplan/UAVPath-v0", "--out", str(tmp_path)])
    assert (
        main(
            [
                "train",
                "--algo",
                "mappo",
                "--timesteps",
                "100",
                "--out",
                str(tmp_path),
                "--env-kwargs",
                f"n_waypoints={K}",
                "--hyperparams",
                "frames_per_batch=100",
                "n_envs=2",
                "minibatch_size=50",
                "minibatch_iters=1",
                "hidden=[16]",
            ]
        )
        == 0
    )
    assert "trained mappo on uavplan/MultiUAVPath-v0" in capsys.readouterr().out
    assert json.loads((tmp_path / "run.json").read_text())["frames"] == 100


# ----------------------------------------------------------------------------- RLlib
def test_ray_extra_imports_rllib():
    pytest.importorskip("ray")
    import ray.rllib  # noqa: F401  (the `ray` extra installs RLlib's dependencies)
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    from baselines.rl.rllib_fleet import make_fleet_env

    env = make_fleet_env({"n_waypoints": K})
    assert isinstance(env, ParallelPettingZooEnv)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"uav_0", "uav_1", "uav_2"}


@pytest.mark.slow  # a local Ray with one remote env runner: ~15 s idle, minutes on a loaded machine
@pytest.mark.ray
def test_rllib_shared_policy_ppo_with_a_remote_env_runner(tmp_path):
    pytest.importorskip("ray")
    from baselines.rl.rllib_fleet import train_rllib

    rec = train_rllib(
        timesteps=200,
        out=tmp_path,
        env_kwargs={"n_waypoints": K},
        num_env_runners=1,
        train_batch_size=100,
        minibatch_size=50,
        num_epochs=1,
        hidden=(16,),
    )
    assert rec["remote_env_runners"] == 1 and rec["timesteps"] >= 200
    assert rec["episode_return_mean"] < 0  # returns are -cost
    with open(tmp_path / "progress.csv", encoding="utf-8") as fh:
        assert len(list(csv.DictReader(fh))) == rec["iterations"]


@pytest.mark.slow  # BenchMARL's default MAPPO (45 minibatch passes of 256-unit MLPs): ~75 CPU-s
def test_benchmarl_snippet_of_docs_rl_runs_as_written(tmp_path, monkeypatch):
    pytest.importorskip("benchmarl")
    import re

    page = (Path(__file__).resolve().parents[1] / "docs" / "rl.md").read_text(encoding="utf-8")
    code = next(b for b in re.findall(r"```python\n(.*?)```", page, flags=re.S) if "UAVFleetVectorTask" in b)
    assert 'cfg.loggers = ["csv"]' in code and "cfg.gamma = 1.0" in code
    monkeypatch.chdir(tmp_path)  # BenchMARL writes its run folder into the working directory
    exec(compile(code, "docs/rl.md", "exec"), {"__name__": "docs_rl"})
    assert list(tmp_path.glob("*/*/scalars")) or list(tmp_path.rglob("*.csv"))


def test_rllib_ids_need_the_package_prefix_and_say_so():
    from baselines.rl.rllib_fleet import remote_env_id

    assert remote_env_id("uavplan/UAVPath-v0") == "uavplan_env:uavplan/UAVPath-v0"
    assert remote_env_id("uavplan_env:uavplan/UAVPathOneShot-v0") == "uavplan_env:uavplan/UAVPathOneShot-v0"
    with pytest.raises(ValueError, match="PettingZoo fleet id"):
        remote_env_id("uavplan/MultiUAVPath-v0")
    with pytest.raises(ValueError, match="prefix makes each remote env runner import uavplan_env"):
        remote_env_id("uavplan/UAVPath-v9")
    pytest.importorskip("ray")
    from baselines.rl.rllib_fleet import ppo_config

    with pytest.raises(ValueError, match=r"PPOConfig\(\).environment\('uavplan_env:uavplan/UAVPath-v0'\)"):
        ppo_config("uavplan/UAVPath-v0")


BATCHED = Path(__file__).resolve().parents[1] / "docs" / "data" / "rl-fleet-batched"


@pytest.mark.skipif(not (BATCHED / "summary.md").exists(), reason="the batched fleet study is not committed yet")
def test_batched_fleet_study_runs_are_what_docs_results_reports(tmp_path):
    import shutil

    import numpy as np
    from fleet_study import main

    runs = [json.loads(p.read_text()) for p in sorted((BATCHED / "runs").glob("*/run.json"))]
    assert runs and all(r["env_form"] == "FleetTorchEnv" and r["evaluations"] == 500_000 for r in runs)
    cost = ue.PathCost(ue.load_scenario("paper-three"))
    for r in runs:  # the greedy path re-scored independently: return == -cost, and the saved path is it
        assert abs(r["gap"]) <= 1e-9 * r["policy_cost"], r
        wp = np.load(BATCHED / "runs" / f"{r['algo']}-s{r['seed']}" / "policy_waypoints.npy")
        assert float(cost(wp[None]).total[0]) == pytest.approx(r["policy_cost"], rel=1e-12)
    shutil.copytree(BATCHED / "runs", tmp_path / "runs")
    assert main(["report", "--out", str(tmp_path)]) == 0
    table = (tmp_path / "summary.md").read_text()
    assert table == (BATCHED / "summary.md").read_text()
    assert table.strip() in (BATCHED.parents[1] / "results.md").read_text()
