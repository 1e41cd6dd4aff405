"""The examples of docs/envs.md and docs/rl.md run as written."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def blocks(page: str, lang: str) -> list[str]:
    text = (ROOT / "docs" / page).read_text(encoding="utf-8")
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_envs_page_quick_start_runs_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = blocks("envs.md", "python")[0]
    assert 'autoreset_mode="SameStep"' in code and "FleetVectorEnv(64)" in code
    exec(compile(code, "docs/envs.md", "exec"), {"__name__": "docs_envs"})


def test_same_step_is_why_the_vector_example_scores_every_call_and_normalize_observation_needs_next_step():
    import gymnasium as gym
    import numpy as np

    import uavplan_env  # noqa: F401

    nxt = gym.make_vec("uavplan/UAVPathOneShot-v0", num_envs=4, vectorization_mode="vector_entry_point")
    nxt.reset(seed=0)
    nxt.step(nxt.action_space.sample())
    _, reward, *_ = nxt.step(nxt.action_space.sample())  # NextStep: this call only resets
    assert np.all(reward == 0)
    same = gym.make_vec(
        "uavplan/UAVPathOneShot-v0", num_envs=4, vectorization_mode="vector_entry_point", autoreset_mode="SameStep"
    )
    with pytest.raises(ValueError, match="NEXT_STEP or DISABLED"):  # Gymnasium's wrapper refuses SameStep
        gym.wrappers.vector.NormalizeObservation(same)
    gym.wrappers.vector.NormalizeObservation(nxt)


def test_rl_zoo_command_of_docs_rl_runs_with_one_thread(tmp_path):
    pytest.importorskip("rl_zoo3")
    cmd = next(b for b in blocks("rl.md", "bash") if "rl_zoo3.train" in b)
    args = shlex.split(cmd.replace("\\\n", " "))
    assert args[:3] == ["python", "-m", "rl_zoo3.train"] and args[args.index("--num-threads") + 1] == "1"
    conf = args.index("--conf-file") + 1
    args[conf] = str(ROOT / args[conf])
    run = [
        sys.executable,
        *args[1:],
        "-n",
        "256",
        "--log-folder",
        str(tmp_path),
        "--eval-freq",
        "-1",
        "--save-freq",
        "-1",
        "--verbose",
        "0",
        "--seed",
        "0",
    ]
    proc = subprocess.run(run, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert list((tmp_path / "ppo").glob("uavplan-UAVPath-v0_1/*.zip"))
    from test_rl_zoo import raw_returns_are_logged, zoo_config_is_ours  # test_rl_zoo's checks of a run

    raw_returns_are_logged(tmp_path / "ppo" / "uavplan-UAVPath-v0_1")
    zoo_config_is_ours(tmp_path / "ppo" / "uavplan-UAVPath-v0_1", "ppo", "uavplan/UAVPath-v0")
