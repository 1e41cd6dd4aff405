"""The one configuration of every uavplan env, with its defaults written once (HighwayEnv style).

Every env (``UAVPath-v0``, ``UAVPathOneShot-v0``, their native vector envs and the PettingZoo
fleet env) takes the same keyword arguments, validated here into a frozen :class:`EnvConfig`::

    gym.make("uavplan/UAVPath-v0", n_waypoints=8, info="rich")
    gym.make("uavplan/UAVPath-v0", config=EnvConfig(n_waypoints=8))     # the same
    multi_uav_v0.parallel_env(**EnvConfig().as_kwargs())                  # every default spelled out

===================  =================  ==========================================================
field                default            meaning
===================  =================  ==========================================================
``scenario``         ``None``           built-in name, TOML path or ``Scenario``; None: the env's
                                        default (:data:`DEFAULT_SCENARIOS`: ``paper-single`` for
                                        the single-UAV envs, ``paper-three`` for the fleet)
``n_waypoints``      ``None``           waypoints per path, int in [2, 200] (None: the scenario's); every
                                        later scenario is copied with it, so spaces never change
``randomize``        ``False``          draw a procedural scenario at each ``reset``
``difficulty``       ``"easy"``         of those scenarios: ``"easy"``, ``"medium"``, ``"hard"``
``kind``             ``"mountain"``     of those scenarios: ``"mountain"``, ``"city"``, ``"suburb"``,
                                        ``"ridge"`` (:func:`uavplan_env.random_scenario`)
``move_scale``       ``1.5``            sequential envs: largest move per axis in nominal steps
                                        (in (0, 1000]); the one-shot envs accept and ignore it, so one set
                                        of kwargs serves both members of a family
``terrain_grid``     ``5``              odd int in [1, 101]: local terrain sampled on a G x G grid
``terrain_spacing``  ``0.06``           grid spacing as a fraction of the map's x span, [1e-3, 1]
``n_threats``        ``3``              int in [0, 1000]: nearest threats in the observation
``render_mode``      ``None``           ``None``, ``"rgb_array"`` or ``"human"``
``info``             ``"flat"``         ``"flat"``: numeric info only (stackable by every vector
                                        library); ``"rich"``: also ``cost_terms`` (a dict) and
                                        ``reason`` (a string), see :mod:`uavplan_env.envs.info`
``teammate_radius``  ``None``           fleet envs: sensing radius for teammates (world units,
                                        > 0); None: every teammate visible. With a radius the
                                        observation gains M - 1 visibility flags
``agent_id``         ``False``          fleet envs: append the agent's one-hot id (M entries)
``team_reward``      ``False``          fleet envs: every agent gets the fleet reward / M instead
                                        of its own share (both sum to the fleet's reward)
``fleet_size``       ``None``           fleet envs: None (the scenario's whole fleet), an int n or
                                        a pair (lo, hi), 1 <= lo <= hi <= M: each reset draws how
                                        many and which of the M UAVs fly
                                        (:mod:`uavplan_env.envs.fleet_size`)
``fly_check``        ``False``          at episode end, fly the path with RotorPy's quadrotor
                                        (:func:`uavplan_env.flight.flight_info`, extra ``fly``) and
                                        put the flown verdict into ``info`` (``flight_feasible``,
                                        ``flight_time``, ``flight_tracking_error_max``; ``rich``:
                                        ``flight_reason``); never into the reward. The Gymnasium
                                        single-UAV envs and the PettingZoo fleet env (whole fleet);
                                        the batched vector envs refuse it (a flight takes seconds)
===================  =================  ==========================================================

The four fleet options (:data:`FLEET_OPTIONS`) are refused by the single-UAV envs unless at
their defaults (:meth:`EnvConfig.check_single`); :mod:`uavplan_env.envs.fleet_core` documents them.

A bad value raises :class:`EnvConfigError` (a ``ValueError``) naming the field and what is
allowed; an unknown keyword raises :class:`UnknownArgumentError` (both an ``EnvConfigError`` and,
as Python's own, a ``TypeError``), listing the known ones.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavplan_env.envs.fleet_size import check_fleet_size
from uavplan_env.envs.observation import check_layout
from uavplan_env.envs.rendering import check_render_mode
from uavplan_env.errors import EnvConfigError, UnknownArgumentError
from uavplan_env.scenario.fields import N_WAYPOINTS
from uavplan_env.world.procedural import KINDS

__all__ = [
    "check_flag",
    "DEFAULT_SCENARIOS",
    "DIFFICULTIES",
    "FLEET_OPTIONS",
    "INFO_MODES",
    "EnvConfig",
    "EnvConfigError",
    "UnknownArgumentError",
    "make_config",
]

#: The scenario an env plays when ``scenario`` is None, by env kind.
DEFAULT_SCENARIOS = {"single": "paper-single", "fleet": "paper-three"}
DIFFICULTIES = ("easy", "medium", "hard")
INFO_MODES = ("flat", "rich")
#: the fields that only the fleet envs read
FLEET_OPTIONS = ("teammate_radius", "agent_id", "team_reward", "fleet_size")


@dataclass(frozen=True)
class EnvConfig:
    """Validated env arguments (see the module docstring for each field's meaning and range)."""

    scenario: Any = None
    n_waypoints: int | None = None
    randomize: bool = False
    difficulty: str = "easy"
    kind: str = "mountain"
    move_scale: float = 1.5
    terrain_grid: int = 5
    terrain_spacing: float = 0.06
    n_threats: int = 3
    render_mode: str | None = None
    info: str = "flat"
    teammate_radius: float | None = None
    agent_id: bool = False
    team_reward: bool = False
    fleet_size: Any = None  # normalised to None or (lo, hi)
    fly_check: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalise the values once, here
        set_(self, "n_waypoints", _n_waypoints(self.n_waypoints))
        set_(self, "randomize", check_flag("randomize", self.randomize))
        if self.difficulty not in DIFFICULTIES:
            raise EnvConfigError(f"difficulty must be one of {DIFFICULTIES}, got {self.difficulty!r}")
        if self.kind not in KINDS:
            raise EnvConfigError(f"kind must be one of {KINDS}, got {self.kind!r}")
        set_(self, "move_scale", _move_scale(self.move_scale))
        try:
            check_layout(self.terrain_grid, self.terrain_spacing, self.n_threats)
            check_render_mode(self.render_mode)
        except ValueError as exc:
            raise EnvConfigError(str(exc)) from None
        set_(self, "terrain_grid", int(self.terrain_grid))
        set_(self, "terrain_spacing", float(self.terrain_spacing))
        set_(self, "n_threats", int(self.n_threats))
        if self.info not in INFO_MODES:
            raise EnvConfigError(f"info must be one of {INFO_MODES}, got {self.info!r}")
        set_(self, "teammate_radius", _radius(self.teammate_radius))
        set_(self, "agent_id", check_flag("agent_id", self.agent_id))
        set_(self, "team_reward", check_flag("team_reward", self.team_reward))
        set_(self, "fleet_size", check_fleet_size(self.fleet_size))
        set_(self, "fly_check", check_flag("fly_check", self.fly_check))
        if self.fly_check:
            from uavplan_env.errors import MissingExtraError
            from uavplan_env.flight import require_rotorpy

            try:
                require_rotorpy()
            except MissingExtraError as exc:
                raise EnvConfigError(f"fly_check=True: {exc}") from None

    def check_not_batched(self, what: str) -> None:
        """Raise :class:`EnvConfigError` for ``fly_check=True`` in a batched env ``what``."""
        if self.fly_check:
            raise EnvConfigError(
                f"{what}: fly_check=True flies each finished episode for seconds; allowed in the Gymnasium "
                "single-UAV envs and the PettingZoo fleet env, False here"
            )

    def check_single(self, what: str) -> None:
        """Raise :class:`EnvConfigError` if a fleet-only option is set away from its default (env ``what``)."""
        default = EnvConfig()
        for name in FLEET_OPTIONS:
            if getattr(self, name) != getattr(default, name):
                raise EnvConfigError(
                    f"{what}: {name} is a fleet-env option (uavplan/MultiUAVPath-v0, FleetVectorEnv); "
                    f"a single-UAV env needs it at its default {getattr(default, name)!r}"
                )

    @property
    def layout(self) -> tuple[int, float, int]:
        """``(terrain_grid, terrain_spacing, n_threats)``: the observation layout."""
        return self.terrain_grid, self.terrain_spacing, self.n_threats

    @property
    def rich_info(self) -> bool:
        return self.info == "rich"

    def scenario_or_default(self, kind: str) -> Any:
        """``scenario``, or the default scenario of env ``kind`` ("single" or "fleet")."""
        return DEFAULT_SCENARIOS[kind] if self.scenario is None else self.scenario

    def as_kwargs(self) -> dict[str, Any]:
        """Every field as a keyword argument (``gym.make(id, **cfg.as_kwargs())``)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


FIELDS = tuple(f.name for f in dataclasses.fields(EnvConfig))


def make_config(config: EnvConfig | Mapping[str, Any] | None, kwargs: Mapping[str, Any], what: str) -> EnvConfig:
    """The :class:`EnvConfig` of an env constructor: ``config`` (or the defaults) updated by ``kwargs``.

    ``what`` names the env in the error for an unknown keyword.
    """
    if config is None:
        base: dict[str, Any] = {}
    elif isinstance(config, EnvConfig):
        base = config.as_kwargs()
    elif isinstance(config, Mapping):
        base = dict(config)
    else:
        raise EnvConfigError(f"config must be an EnvConfig, a mapping or None, got {type(config).__name__}")
    merged = {**base, **kwargs}
    unknown = [k for k in merged if k not in FIELDS]
    if unknown:
        raise UnknownArgumentError(
            f"{what}() got an unexpected keyword argument {unknown[0]!r}; allowed: {', '.join(FIELDS)}"
        )
    return EnvConfig(**merged)


def _n_waypoints(n: Any) -> int | None:
    if n is None:
        return None
    lo, hi = N_WAYPOINTS  # the Scenario field's range (path.n_waypoints), named here as the env argument
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not lo <= n <= hi:
        raise EnvConfigError(f"n_waypoints must be an int in [{lo}, {hi}] or None, got {n!r}")
    return int(n)


def check_flag(name: str, value: Any) -> bool:
    """A bool argument (numpy bools too); EnvConfigError naming ``name`` otherwise."""
    if not isinstance(value, (bool, np.bool_)):
        raise EnvConfigError(f"{name} must be True or False, got {value!r}")
    return bool(value)


#: largest ``teammate_radius`` (world units): the largest world coordinate (``MAX_ABS`` = 1e9) times 10
#: is farther than any two points of a loaded map, and its square stays finite (1e308 overflowed)
MAX_TEAMMATE_RADIUS = 1e10


def _radius(value: Any) -> float | None:
    if value is None:
        return None
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    if not ok or not 0 < value <= MAX_TEAMMATE_RADIUS:  # a two-sided range: NaN and inf fail it
        raise EnvConfigError(
            f"teammate_radius must be None or a number in (0, {MAX_TEAMMATE_RADIUS:g}] (world units; "
            f"MAX_TEAMMATE_RADIUS), got {value!r}"
        )
    return float(value)


#: largest ``move_scale``: with at most 200 waypoints a move of 1000 nominal steps already crosses the
#: map 5 times; beyond it ``move_scale * span`` could overflow and a valid action turn into NaN
MAX_MOVE_SCALE = 1000.0


def _move_scale(value: Any) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not 0 < value <= MAX_MOVE_SCALE:  # a two-sided range: NaN and inf fail it, any int compares
        raise EnvConfigError(f"move_scale must be a number in (0, {MAX_MOVE_SCALE:g}] (MAX_MOVE_SCALE), got {value!r}")
    return float(value)
