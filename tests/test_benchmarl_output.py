"""What ``uavplan train --algo mappo|ippo`` prints through BenchMARL: no bar with --no-progress, a bar
in cost units otherwise, and none of the torchrl deprecations BenchMARL's own calls raise."""

from __future__ import annotations

import warnings

import pytest

pytest.importorskip("benchmarl")


def test_no_progress_disables_benchmarls_bar_and_its_torchrl_deprecations(capsys) -> None:
    import benchmarl.experiment.experiment as bx

    from baselines.rl.benchmarl_fleet import benchmarl_output

    kept = bx.tqdm
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with benchmarl_output(progress=False, reward_scale=1e-4):
            bar = bx.tqdm(total=3)  # as Experiment._collection_loop builds it
            bar.set_description("mean return = -0.05", refresh=False)
            bar.update()
            bar.close()
            warnings.warn("SyncDataCollector has been deprecated and will be removed", DeprecationWarning, stacklevel=1)
    assert bx.tqdm is kept
    assert capsys.readouterr().err == ""
    assert not [w for w in caught if "SyncDataCollector" in str(w.message)]


def test_benchmarls_bar_reads_the_mean_return_in_cost_units(capsys) -> None:
    import benchmarl.experiment.experiment as bx

    from baselines.rl.benchmarl_fleet import benchmarl_output

    with benchmarl_output(progress=True, reward_scale=1e-4):
        bar = bx.tqdm(total=3)
        bar.set_description("mean return = -0.05", refresh=False)
        assert bar.desc.startswith("mean fleet return -500.0")
        bar.close()
