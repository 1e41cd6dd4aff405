"""examples/: each script runs as documented (docs/rl.md), on a small budget."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torchrl")


def test_mappo_fleet_torchrl_trains_a_few_hundred_frames_and_rescores_its_fleets(capsys):
    from examples import mappo_fleet_torchrl as ex

    ret, cost = ex.main(["--frames", "240", "--num-envs", "8", "--minibatch", "64", "--hidden", "16"])
    out = capsys.readouterr().out
    assert out.count("iteration ") == 3 and "UAVs flying" in out
    assert ret.shape == cost.shape == (8,) and np.all(np.isfinite(cost)) and np.all(cost > 0)
    np.testing.assert_allclose(ret, -cost, rtol=1e-9)  # the fleet return is minus the re-scored cost


def test_the_example_helpers_expand_done_and_mask_absent_uavs():
    import torch
    from tensordict import TensorDict

    from examples.mappo_fleet_torchrl import expand_done, masked_mean, teammate_flags

    td = TensorDict(
        {"next": {"done": torch.tensor([[True], [False]]), "terminated": torch.tensor([[True], [False]])}},
        batch_size=[2],
    )
    expand_done(td, 3)
    assert td.get(("next", "uav", "done")).shape == (2, 3, 1)
    assert td.get(("next", "uav", "terminated"))[0].all() and not td.get(("next", "uav", "terminated"))[1].any()
    x = torch.tensor([[1.0, 2.0, 100.0], [3.0, 4.0, 5.0]])
    mask = torch.tensor([[True, True, False], [True, True, True]])
    assert masked_mean(x, mask).item() == pytest.approx(15.0 / 5)  # the absent UAV's 100 is left out
    assert masked_mean(x, None).item() == pytest.approx(x.mean().item())
    obs = torch.arange(20.0).reshape(1, 20)
    assert teammate_flags(obs, 3).tolist() == [[18.0, 19.0]]
    assert teammate_flags(obs, 3, agent_id=True).tolist() == [[15.0, 16.0]]
