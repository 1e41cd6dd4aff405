"""Helpers shared by every env: scenario resolution and models, action and reset-option checks.

Nothing here depends on Gymnasium or PettingZoo; the env classes are thin layers over these
functions and over :mod:`uavplan_env.envs.core`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan_env._arrays import float_array, short
from uavplan_env.envs.observation import ObservationBuilder
from uavplan_env.errors import ArgumentError, ArgumentTypeError, EnvConfigError, NotResetError, ScenarioError

if TYPE_CHECKING:
    from uavplan_env.cost import PathCost
    from uavplan_env.cost.problem import PlanningProblem
    from uavplan_env.scenario import Scenario


def resolve_scenario(scenario: Any, *, n_waypoints: int | None, n_uav: int | None, what: str) -> Scenario:
    """Return a validated ``Scenario`` from a built-in name, a TOML path or a ``Scenario``.

    Args:
        scenario: anything :func:`uavplan_env.load_scenario` accepts.
        n_waypoints: if not None, the scenario is copied with this many waypoints per UAV.
        n_uav: if not None, the scenario must have exactly this many UAVs.
        what: the argument name used in error messages (``"scenario"``, ``"options['scenario']"``).
    """
    import uavplan_env as ue

    try:
        sc = ue.load_scenario(scenario)
    except ScenarioError as exc:  # the type is kept: a scenario problem stays a ScenarioError
        raise ScenarioError(f"{what}: {exc}") from exc
    except (TypeError, ValueError, FileNotFoundError, KeyError) as exc:
        raise EnvConfigError(f"{what}: {exc}") from exc
    if n_waypoints is not None and int(sc.n_waypoints) != int(n_waypoints):
        sc = sc.replace(n_waypoints=int(n_waypoints))
    if n_uav is not None and sc.n_uav != n_uav:
        raise EnvConfigError(
            f"{what} has {sc.n_uav} UAVs but this env needs exactly {n_uav}; "
            "pass a scenario with that many UAVs (single-UAV envs: e.g. 'paper-single')"
        )
    return sc


def scenario_for_reset(
    option: Any,
    randomize: bool,
    rng: Callable[[], np.random.Generator],
    difficulty: str,
    n_waypoints: int,
    n_uav: int,
    kind: str,
) -> Scenario | None:
    """The scenario a ``reset`` switches to, or None to keep the current one.

    ``option`` is ``options["scenario"]`` (or None): it wins. Otherwise, when ``randomize``, a
    procedural scenario of ``kind`` is drawn by :func:`uavplan_env.random_scenario` from ``rng()`` (a callable,
    so the generator is only touched when a scenario is drawn).
    """
    if option is not None:
        return resolve_scenario(option, n_waypoints=n_waypoints, n_uav=n_uav, what="options['scenario']")
    if not randomize:
        return None
    import uavplan_env as ue

    drawn = ue.random_scenario(rng(), difficulty=difficulty, n_uav=n_uav, n_waypoints=n_waypoints, kind=kind)
    return resolve_scenario(drawn, n_waypoints=n_waypoints, n_uav=n_uav, what="random scenario")


def scenario_models(
    sc: Scenario, layout: tuple[int, float, int], n_uav: int
) -> tuple[PathCost, PlanningProblem, ObservationBuilder]:
    """``(cost, problem, builder)`` of scenario ``sc``: its :class:`uavplan_env.PathCost`, the
    :class:`uavplan_env.PlanningProblem` scored by that same cost model (one cost model per
    scenario) and the :class:`~uavplan_env.envs.observation.ObservationBuilder` for ``layout``
    ``(terrain_grid, terrain_spacing, n_threats)`` and ``n_uav`` UAVs."""
    import uavplan_env as ue

    cost = ue.PathCost(sc)
    problem = ue.PlanningProblem(sc, cost=cost, encoding="free")  # env actions move x, y, z per waypoint
    return cost, problem, ObservationBuilder(sc, cost, *layout, n_uav=n_uav)


def check_reset_options(options: Any, allowed: tuple[str, ...], tolerated: tuple[str, ...] = ()) -> dict[str, Any]:
    """Validate ``reset(options=...)``: None or a mapping whose keys are all in ``allowed``.

    Returns a plain dict copy without the ``tolerated`` keys (accepted and ignored). Raises
    ``ValueError`` naming the unknown option and the allowed keys.
    """
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ArgumentError(f"reset options must be a dict or None, got {type(options).__name__}")
    unknown = [k for k in options if k not in allowed and k not in tolerated]
    if unknown:
        raise ArgumentError(f"reset options: unknown key {unknown[0]!r}; allowed keys: {', '.join(map(repr, allowed))}")
    return {k: v for k, v in options.items() if k in allowed}


def check_seed(seed: Any, name: str = "seed") -> int | None:
    """A reset's ``seed``: None or an int >= 0 (what ``gymnasium.utils.seeding.np_random`` takes),
    else one ``ArgumentTypeError`` / ``ArgumentError`` naming it (``name``, e.g. ``"seed[1]"`` for an
    entry of a vector env's list; Gymnasium's own text says "Seed must be a python integer" for a
    numpy integer too). No upper bound: ``numpy.random.SeedSequence`` takes any integer >= 0."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise ArgumentTypeError(f"{name}: got {short(seed)} ({type(seed).__name__}); allowed: None or an integer >= 0")
    if seed < 0:
        raise ArgumentError(f"{name}: got {seed}; allowed: None or an integer >= 0")
    return int(seed)


def check_action(action: Any, shape: tuple[int, ...], what: str = "action") -> np.ndarray:
    """Validate an action and clip it to [-1, 1].

    Returns a float64 array of ``shape``. Raises ``ArgumentTypeError`` for anything but real numbers
    (complex, bool, text, ragged), ``ArgumentError`` (a ``ValueError``) when the shape differs
    (naming the expected shape) or when any entry is NaN or infinite. Entries outside [-1, 1] are clipped.
    """
    a = float_array(action, what, f"a float array of shape {shape} (complex, bool and text entries are refused)")
    if a.shape != shape:
        raise ArgumentError(f"{what} must have shape {shape}, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ArgumentError(f"{what} contains NaN or infinite values; every entry must be finite")
    return np.minimum(np.maximum(a, -1.0), 1.0)


def needs_reset(name: str) -> NotResetError:
    """The error raised when stepping an env whose episode has ended (or never started)."""
    return NotResetError(f"{name}: the episode has ended (or reset() was never called); call reset() before step()")
