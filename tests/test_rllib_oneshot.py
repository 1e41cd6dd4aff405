"""RLlib on the one-shot fleet samples: each env runner returns small fragments of one-step
episodes well inside RLlib's sample timeout (it sampled 0 steps per iteration and wrote nothing
in 600 s with RLlib's defaults), and a run that samples nothing stops with one error."""

from __future__ import annotations

import pytest

pytest.importorskip("ray.rllib")

from baselines.rl import rllib_fleet  # noqa: E402
from uavplan_env.registration import FLEET  # noqa: E402

pytestmark = pytest.mark.ray


def test_the_one_shot_fleet_samples_in_small_fragments_with_a_long_timeout() -> None:
    one = rllib_fleet.ppo_config(FLEET.oneshot)
    assert one.rollout_fragment_length == rllib_fleet.ONE_SHOT_FRAGMENT
    assert one.sample_timeout_s == rllib_fleet.SAMPLE_TIMEOUT_S >= 600
    assert rllib_fleet.ppo_config(FLEET.sequential).rollout_fragment_length == "auto"


@pytest.mark.slow
def test_rllib_ppo_trains_on_the_one_shot_fleet(tmp_path) -> None:
    rec = rllib_fleet.train_rllib(
        FLEET.oneshot, timesteps=200, out=tmp_path, train_batch_size=200, minibatch_size=50, num_epochs=1
    )
    assert rec["timesteps"] >= 200 and (tmp_path / "run.json").exists()
