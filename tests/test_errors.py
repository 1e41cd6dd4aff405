"""One error base per package, each error also the built-in type callers expect, and types kept
when an error passes through another layer (a bad scenario given to an env stays a ScenarioError)."""

from __future__ import annotations

import gymnasium as gym
import pytest

import baselines.errors as be
import optimizers
import optimizers.errors as oe
import uavplan_env  # noqa: F401  (registers the ids)
import uavplan_env.errors as ue


@pytest.mark.parametrize(
    ("cls", "base", "builtin"),
    [
        (ue.ScenarioError, ue.UavplanEnvError, ValueError),
        (ue.EnvConfigError, ue.UavplanEnvError, ValueError),
        (ue.UnknownArgumentError, ue.EnvConfigError, TypeError),
        (ue.NotResetError, ue.UavplanEnvError, RuntimeError),
        (ue.MissingExtraError, ue.UavplanEnvError, ImportError),
        (oe.MissingLibraryError, oe.OptimizerError, ImportError),
        (be.BenchError, be.BaselinesError, ValueError),
        (be.ModelTrustError, be.BaselinesError, ValueError),
        (be.BudgetExceeded, be.BaselinesError, RuntimeError),
        (be.MissingExtra, be.BaselinesError, ImportError),
    ],
)
def test_every_error_has_its_package_base_and_a_builtin_type(cls: type, base: type, builtin: type) -> None:
    assert issubclass(cls, base) and issubclass(cls, builtin)


def test_the_public_names_are_the_errors_module_classes() -> None:
    from baselines.bench.spec import BenchError
    from baselines.rl.safeload import ModelTrustError
    from optimizers.registry import MissingLibraryError
    from uavplan_env.envs.config import EnvConfigError

    assert uavplan_env.ScenarioError is ue.ScenarioError and EnvConfigError is ue.EnvConfigError
    assert BenchError is be.BenchError and ModelTrustError is be.ModelTrustError
    assert MissingLibraryError is oe.MissingLibraryError


def test_a_bad_scenario_given_to_an_env_stays_a_scenario_error(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nradars = 5\n')
    with pytest.raises(ue.ScenarioError, match="scenario"):
        gym.make("uavplan/UAVPath-v0", scenario=str(bad))


def test_a_bad_env_argument_is_an_env_config_error() -> None:
    with pytest.raises(ue.EnvConfigError, match="n_waypoints"):
        gym.make("uavplan/UAVPath-v0", n_waypoints=1)


def test_an_unknown_algorithm_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="nope"):
        optimizers.create("nope", 0.0, 1.0, dim=2)
