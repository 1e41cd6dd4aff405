"""rl-zoo3 runs our hyperparameter files as they are (``python -m rl_zoo3.train``, a few hundred steps).

Needs the ``zoo`` extra (rl-zoo3); skipped without it. The fleet entries are ours: rl-zoo3 cannot
build PettingZoo ids, and the files say so.
"""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest
import yaml

from baselines.rl import zoo

FAST = {"ppo": "uavplan/UAVPathOneShot-v0", "sac": "uavplan/UAVPath-v0", "td3": "uavplan/UAVPathOneShot-v0"}


def run_zoo(algo: str, env_id: str, tmp_path, steps: int = 300):
    pytest.importorskip("rl_zoo3")
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        algo,
        "--env",
        env_id,
        "--gym-packages",
        "uavplan_env",
        "--conf-file",
        str(zoo.hyperparams_path(algo)),
        "-n",
        str(steps),
        "--seed",
        "0",
        "--log-folder",
        str(tmp_path),
        "--eval-freq",
        "-1",
        "--save-freq",
        "-1",
        "--verbose",
        "0",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    run = tmp_path / algo / f"{env_id.replace('/', '-')}_1"
    assert (run / f"{env_id.replace('/', '-')}.zip").exists()
    raw_returns_are_logged(run)
    return run


def raw_returns_are_logged(run) -> None:
    returns = []
    for f in run.glob("*.monitor.csv"):
        with open(f, encoding="utf-8") as fh:
            fh.readline()  # the Monitor JSON header
            returns += [float(r["r"]) for r in csv.DictReader(fh)]
    assert returns and np.all(np.asarray(returns) < 0)  # raw returns (= -cost) logged inside VecNormalize


def zoo_config_is_ours(run, algo: str, env_id: str) -> None:
    """The zoo's own dump of the hyperparameters it used (an OrderedDict, hence the unsafe loader) is
    our file's entry."""
    config = yaml.unsafe_load((run / env_id.replace("/", "-") / "config.yml").read_text())
    ours = zoo.load_hyperparams(algo, env_id)
    assert config["gamma"] == 1.0 and config["n_envs"] == ours["n_envs"] and config["policy"] == ours["policy"]


@pytest.mark.parametrize(
    "algo",
    [
        # ppo.yml runs in the default suite as docs/rl.md's command (tests/test_env_examples.py, with the
        # same checks, on UAVPath-v0); its one-shot entry, a second 10 s rl-zoo3 run, under -m slow
        pytest.param("ppo", marks=pytest.mark.slow),
        "sac",
        "td3",
    ],
)
def test_rl_zoo_trains_with_each_hyperparameter_file(algo, tmp_path):
    zoo_config_is_ours(run_zoo(algo, FAST[algo], tmp_path), algo, FAST[algo])


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(FAST))
def test_rl_zoo_trains_the_other_single_uav_id(algo, tmp_path):
    other = "uavplan/UAVPath-v0" if FAST[algo].endswith("OneShot-v0") else "uavplan/UAVPathOneShot-v0"
    run_zoo(algo, other, tmp_path)


def test_fleet_entries_are_marked_as_not_zoo_runnable():
    text = zoo.hyperparams_path("ppo").read_text(encoding="utf-8")
    table = yaml.safe_load(text)
    fleet = [k for k in table if "Multi" in k]
    assert fleet, "the PPO file has fleet entries"
    marker = text.index("NOT runnable by rl-zoo3")
    assert all(text.index(f"{k}:") > marker for k in fleet)
    for entry in table.values():  # nothing rl-zoo3 would choke on: no names where it wants classes
        assert "activation_fn" not in (entry.get("policy_kwargs") or {})


def test_tuned_fleet_entry_builds_shared_policy_ppo():
    """ppo-fleet-tuned.yml (the searched entry of docs/results.md) is a valid ppo.yml-style entry."""
    from fleet_study import TUNED

    from baselines.rl.train import make_env, make_model
    from uavplan_env.registration import FLEET

    hp = zoo.load_hyperparams("ppo", FLEET.sequential, {"n_envs": 1}, path=TUNED)
    assert hp["gamma"] == 1.0 and "NOT" not in str(hp)
    text = TUNED.read_text(encoding="utf-8")
    assert ".venv/bin/python scripts/fleet_study.py search" in text and "not for rl-zoo3" in text
    venv = make_env(FLEET.sequential, 1, seed=0, normalize=hp["normalize"], gamma=hp["gamma"])
    model = make_model("ppo", venv, hp, seed=0, fleet=True)
    assert model.n_steps == hp["n_steps"] and model.batch_size == hp["batch_size"]
    venv.close()
