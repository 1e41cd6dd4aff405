"""Native vector versions of the single-UAV envs: all copies scored by one batched cost call.

``gym.make_vec("uavplan/UAVPathOneShot-v0", num_envs=N, vectorization_mode="vector_entry_point")``
(or ``UAVPath-v0``) builds these classes. They give the same observations, rewards, flags and
infos as ``gymnasium.vector.SyncVectorEnv`` over ``gym.make`` copies with the same seeds (copy
``i`` of ``reset(seed=s)`` is seeded with ``s + i``; ``tests/test_env_vector.py`` checks it), but
each step decodes the ``(N, ...)`` action batch at once and calls ``PathCost`` once for all copies.

Extra arguments (besides those of the single env, and ``num_envs``):

* ``autoreset_mode``: ``"NextStep"`` (default, as Gymnasium's vector envs) or ``"SameStep"``
  (an ending copy is reset in the same call; its last observation and info are in
  ``info["final_obs"]`` / ``info["final_info"]``). With the one-shot env, ``SameStep`` makes every
  call score ``N`` paths, ``NextStep`` only every other call.
* ``max_episode_steps``: accepted for ``make_vec``; episodes end on their own after ``K`` (or 1)
  steps, so it must be None or at least that.

With ``randomize=True`` every copy has its own procedural scenario and so its own cost model:
then each call makes one cost call per copy (still no Python loop over waypoints or terms).
Actions are checked as in the single env, for every row: shape ``(N, ...)``, finite, clipped.
"""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike

from uavplan_env.cost import TERMS, CostResult
from uavplan_env.envs import _common as C
from uavplan_env.envs.config import EnvConfig, EnvConfigError, make_config
from uavplan_env.envs.core import OneShotDecoder, SequentialPlanner
from uavplan_env.envs.info import TERM_KEYS, reason_codes
from uavplan_env.envs.observation import observation_bounds
from uavplan_env.envs.rendering import RENDER_FPS, frame

if TYPE_CHECKING:
    from uavplan_env.scenario import Scenario

RESET_OPTIONS = ("scenario", "reset_mask")

#: which of a group's copies: all of them (a slice) or an integer index array
Local = slice | np.ndarray
#: what ``_step_group`` returns: (obs, reward, done, res, step, waypoints (rows, K, 3))
GroupStep = tuple[np.ndarray, np.ndarray, np.ndarray, CostResult, np.ndarray, np.ndarray]


class _Group:
    """Copies sharing one scenario: its cost model, problem, observation builder and state."""

    # set by the env's ``_init_group``: the one-shot env's decoder, final observation and flown
    # waypoints (rows, 1, K, 3); the sequential env's planner
    decoder: OneShotDecoder
    end_obs: np.ndarray
    flown: np.ndarray
    planner: SequentialPlanner

    def __init__(self, env: _UAVVectorBase, sc: Scenario, rows: np.ndarray) -> None:
        self.scenario = sc
        self.rows = rows
        self.cost, self.problem, self.builder = C.scenario_models(sc, env.config.layout, 1)
        self.start = np.asarray(sc.starts, dtype=np.float64)[:1]
        self.goal = np.asarray(sc.goals, dtype=np.float64)[:1]
        self.start_obs = self.builder.build(self.start, self.goal, np.zeros(1))[0]
        env._init_group(self)

    def local(self, rows: np.ndarray, all_rows: bool) -> Local:
        """Index of ``rows`` inside this group (a slice when they are all of its rows, in order)."""
        if all_rows:
            return slice(None)
        return np.searchsorted(self.rows, rows)


class _UAVVectorBase(VectorEnv):
    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        config: EnvConfig | dict[str, Any] | None,
        autoreset_mode: str | AutoresetMode,
        max_episode_steps: int | None,
        kwargs: dict[str, Any],
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.config = cfg = make_config(config, kwargs, type(self).__name__)
        cfg.check_not_batched(type(self).__name__)
        cfg.check_single(type(self).__name__)
        self.randomize = cfg.randomize
        self.difficulty = cfg.difficulty
        if cfg.render_mode == "human":
            raise EnvConfigError("the vector envs support render_mode None or 'rgb_array' (one frame per copy)")
        self.render_mode = cfg.render_mode
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError as exc:
            raise ValueError(
                f"autoreset_mode must be one of {[m.value for m in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)]}, "
                f"got {autoreset_mode!r}"
            ) from exc
        if self.autoreset_mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode 'Disabled' is not supported; use 'NextStep' or 'SameStep'")
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        sc = C.resolve_scenario(
            cfg.scenario_or_default("single"), n_waypoints=cfg.n_waypoints, n_uav=1, what="scenario"
        )
        self.n_waypoints = int(sc.n_waypoints)
        if max_episode_steps is not None and max_episode_steps < self._episode_length():
            raise ValueError(
                f"max_episode_steps must be None or >= {self._episode_length()} (episodes end by themselves), "
                f"got {max_episode_steps!r}"
            )
        low, high = observation_bounds(cfg.terrain_grid, cfg.n_threats)
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.single_action_space = spaces.Box(-1.0, 1.0, self._action_shape(), dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._groups = [_Group(self, sc, np.arange(self.num_envs))]
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._active = np.zeros(self.num_envs, dtype=np.bool_)  # between reset() and the episode's end
        self._obs = np.zeros((self.num_envs, low.size), dtype=np.float32)

    # subclass hooks -----------------------------------------------------------------------------
    def _episode_length(self) -> int:
        raise NotImplementedError

    def _action_shape(self) -> tuple[int, ...]:
        raise NotImplementedError

    def _init_group(self, g: _Group) -> None:
        raise NotImplementedError

    def _reset_group_rows(self, g: _Group, local: Local) -> None:
        raise NotImplementedError

    def _step_group(self, g: _Group, rows: np.ndarray, local: Local, actions: np.ndarray) -> GroupStep:
        """Step ``rows`` of group ``g``; returns (obs, reward, done, res, step, waypoints (rows, K, 3))."""
        raise NotImplementedError

    # scenarios ----------------------------------------------------------------------------------
    @property
    def scenarios(self) -> tuple[Scenario, ...]:
        """The ``Scenario`` of every copy, ``(num_envs,)``."""
        out: dict[int, Scenario] = {}
        for g in self._groups:
            for r in g.rows:
                out[int(r)] = g.scenario
        return tuple(out[i] for i in range(self.num_envs))

    def _rng(self, i: int) -> np.random.Generator:
        rng = self._rngs[i]
        if rng is None:
            rng, _ = seeding.np_random()
            self._rngs[i] = rng
        return rng

    def _reset_rows(self, rows: np.ndarray, scenario_option: Any = None) -> None:
        """Reset copies ``rows`` (a new scenario each when randomising) and write their observations."""
        if self.randomize:
            by_row = {int(g.rows[0]): g for g in self._groups}
            for i in rows:
                i = int(i)
                sc = C.scenario_for_reset(
                    scenario_option, True, partial(self._rng, i), self.difficulty, self.n_waypoints, 1, self.config.kind
                )
                assert sc is not None, "randomize=True always gives a scenario"
                by_row[i] = _Group(self, sc, np.array([i]))
                self._obs[i] = by_row[i].start_obs
            self._groups = [by_row[i] for i in sorted(by_row)]
            return
        # not randomising: the generator is never drawn from (only the option can switch the scenario)
        sc = C.scenario_for_reset(
            scenario_option, False, partial(self._rng, 0), self.difficulty, self.n_waypoints, 1, self.config.kind
        )
        if sc is not None:
            self._groups = [_Group(self, sc, np.arange(self.num_envs))]
        g = self._groups[0]
        self._reset_group_rows(g, g.local(rows, rows.size == self.num_envs))
        self._obs[rows] = g.start_obs

    def _seeds(self, seed: Any) -> list[int | None]:
        """``reset``'s ``seed`` as one seed per copy: None, an int ``s >= 0`` (copy ``i`` gets ``s + i``,
        as ``SyncVectorEnv``) or a list/tuple/1-D array of ``num_envs`` entries, each None or an int >= 0.
        Anything else is one ``ArgumentTypeError`` / ``ArgumentError`` naming ``seed`` (or ``seed[i]``)."""
        if seed is None or isinstance(seed, (int, np.integer, bool, np.bool_)):
            s = C.check_seed(seed)
            if s is None:
                return [None] * self.num_envs
            self._np_random, self._np_random_seed = seeding.np_random(s)
            return [s + i for i in range(self.num_envs)]
        allowed = f"None, an integer >= 0 or a list of num_envs={self.num_envs} such seeds"
        if isinstance(seed, np.ndarray) and seed.ndim != 1:
            raise C.ArgumentTypeError(f"seed: got an array of shape {seed.shape}; allowed: {allowed}")
        if not isinstance(seed, (list, tuple, np.ndarray)):
            raise C.ArgumentTypeError(f"seed: got {C.short(seed)} ({type(seed).__name__}); allowed: {allowed}")
        if len(seed) != self.num_envs:
            raise C.ArgumentError(f"seed: a list of seeds must have num_envs={self.num_envs} entries, got {len(seed)}")
        return [C.check_seed(v, f"seed[{i}]") for i, v in enumerate(seed)]

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seeds = self._seeds(seed)
        options = C.check_reset_options(options, RESET_OPTIONS)
        mask = options.pop("reset_mask", None)
        if mask is None:
            rows = np.arange(self.num_envs)
        else:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
                raise C.ArgumentError(
                    f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) with a True entry"
                )
            rows = np.flatnonzero(mask)
        scenario_option = options.get("scenario")
        if scenario_option is not None and not self.randomize and rows.size != self.num_envs:
            raise C.ArgumentError("options['scenario'] applies to every copy; it cannot be combined with a reset_mask")
        for i in rows:
            if seeds[i] is not None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
        self._reset_rows(rows, scenario_option)
        self._autoreset[rows] = False
        self._active[rows] = True
        return self._obs.copy(), {}

    def step(self, actions: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        n = self.num_envs
        a = C.check_action(actions, (n, *self._action_shape()), "actions")
        if not (self._active | self._autoreset).all():
            raise C.needs_reset(type(self).__name__)
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=np.bool_)
        stepping = ~self._autoreset
        if not same_step and self._autoreset.any():
            rows = np.flatnonzero(self._autoreset)
            self._reset_rows(rows)
            self._active[rows] = True
        batch = _InfoBatch(n, self.config.rich_info)
        for g in self._groups:
            rows = g.rows[stepping[g.rows]]
            if rows.size == 0:
                continue
            obs, reward, done, res, step, wp = self._step_group(
                g, rows, g.local(rows, rows.size == g.rows.size), a[rows]
            )
            self._obs[rows] = obs
            rewards[rows] = reward
            terminated[rows] = done
            batch.add(rows, res, step, done, wp)
        info: dict[str, Any] = {}
        if same_step:
            ended = np.flatnonzero(terminated)
            batch.write(info, keep=~terminated)
            if ended.size:
                final_obs = np.full(n, None, dtype=object)
                for i in ended:  # Gymnasium's layout: an object array holding one array per copy
                    final_obs[i] = self._obs[i].copy()
                final_info: dict[str, Any] = {}
                batch.write(final_info, keep=terminated)
                info["final_obs"], info["_final_obs"] = final_obs, terminated.copy()
                info["final_info"], info["_final_info"] = final_info, terminated.copy()
                self._reset_rows(ended)
        else:
            batch.write(info, keep=np.ones(n, dtype=np.bool_))
            self._autoreset = terminated.copy()
            self._active[terminated] = False
        return self._obs.copy(), rewards, terminated, np.zeros(n, dtype=np.bool_), info

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None:
            return None
        return tuple(frame(sc, w) for sc, w in zip(self.scenarios, self._render_waypoints(), strict=True))

    def _render_waypoints(self) -> list[np.ndarray]:
        raise NotImplementedError


class _InfoBatch:
    """Per-copy step infos, laid out as ``SyncVectorEnv`` does (``key`` array + ``_key`` mask)."""

    def __init__(self, n: int, rich: bool) -> None:
        self.n = n
        self.rich = rich
        #: (rows, res, step, done, waypoints (rows, K, 3)) of each stepped group
        self.parts: list[tuple[np.ndarray, CostResult, np.ndarray, np.ndarray, np.ndarray]] = []

    def add(self, rows: np.ndarray, res: CostResult, step: np.ndarray, done: np.ndarray, wp: np.ndarray) -> None:
        self.parts.append((rows, res, step, done, wp))

    def write(self, target: dict[str, Any], keep: np.ndarray) -> None:
        n = self.n
        for rows, res, step, done, wp in self.parts:
            sel = keep[rows]
            if not sel.any():
                continue
            r = rows[sel]
            _put(target, "cost", n, r, np.asarray(res.total, dtype=np.float64)[sel], np.float64)
            for t in TERMS:
                _put(target, TERM_KEYS[t], n, r, np.asarray(res.terms[t], dtype=np.float64)[sel], np.float64)
            feasible = np.asarray(res.feasible, dtype=np.bool_)
            _put(target, "feasible", n, r, feasible[sel], np.bool_)
            reasons = np.asarray(res.reason)[sel]
            _put(target, "reason_code", n, r, reason_codes(reasons), np.int64)
            _put(target, "is_success", n, r, (feasible & done)[sel], np.bool_)
            _put(target, "step", n, r, step[sel], np.int64)
            _put(target, "waypoints", n, r, wp[sel], np.float64, wp.shape[1:])
            if self.rich:
                terms = target.setdefault("cost_terms", {})
                for t in TERMS:
                    _put(terms, t, n, r, np.asarray(res.terms[t], dtype=np.float64)[sel], np.float64)
                _mark(target, "cost_terms", n, r)
                _put(target, "reason", n, r, reasons.astype(object), object)  # Python str


def _put(
    target: dict[str, Any],
    key: str,
    n: int,
    rows: np.ndarray,
    values: np.ndarray,
    dtype: type,
    shape: tuple[int, ...] = (),
) -> None:
    if key not in target:
        target[key] = np.full(n, None, dtype=object) if dtype is object else np.zeros((n, *shape), dtype=dtype)
    target[key][rows] = values
    _mark(target, key, n, rows)


def _mark(target: dict[str, Any], key: str, n: int, rows: np.ndarray) -> None:
    mask = target.setdefault("_" + key, np.zeros(n, dtype=np.bool_))
    mask[rows] = True


class UAVPathOneShotVectorEnv(_UAVVectorBase):
    """``num_envs`` copies of :class:`uavplan_env.envs.one_shot.UAVPathOneShotEnv`, one cost call per step.

    Actions ``(num_envs, 3K)`` float32 in [-1, 1]; observations ``(num_envs, D)`` float32; see the
    single env for their meaning and the module docstring for the extra arguments.
    """

    def __init__(
        self,
        num_envs: int = 1,
        config: EnvConfig | dict | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        **kwargs: Any,
    ):
        super().__init__(num_envs, config, autoreset_mode, max_episode_steps, kwargs)

    def _episode_length(self) -> int:
        return 1

    def _action_shape(self) -> tuple[int, ...]:
        return (3 * self.n_waypoints,)

    def _init_group(self, g: _Group) -> None:
        g.decoder = OneShotDecoder(g.problem)
        g.end_obs = g.builder.build(g.goal, g.goal, np.ones(1))[0]
        g.flown = np.zeros((g.rows.size, 1, self.n_waypoints, 3))
        g.flown[:] = g.problem.straight_line()  # the straight reference until a step

    def _reset_group_rows(self, g: _Group, local: Local) -> None:
        pass  # a one-shot copy has no state besides its scenario

    def _step_group(self, g: _Group, rows: np.ndarray, local: Local, actions: np.ndarray) -> GroupStep:
        wp = g.decoder.waypoints(actions)
        res = g.cost(wp)
        g.flown[local] = wp
        done = np.ones(rows.size, dtype=np.bool_)
        return (
            g.end_obs,
            -np.asarray(res.total, dtype=np.float64),
            done,
            res,
            np.ones(rows.size, np.int64),
            np.array(wp[:, 0], dtype=np.float64),
        )

    def _render_waypoints(self) -> list[np.ndarray]:
        out: dict[int, np.ndarray] = {}
        for g in self._groups:
            for j, r in enumerate(g.rows):
                out[int(r)] = g.flown[j]
        return [out[i] for i in range(self.num_envs)]


class UAVPathVectorEnv(_UAVVectorBase):
    """``num_envs`` copies of :class:`uavplan_env.envs.single_uav.UAVPathEnv`, one cost call per step.

    Actions ``(num_envs, 3)`` float32 in [-1, 1]; observations ``(num_envs, D)`` float32; see the
    single env for their meaning and the module docstring for the extra arguments.
    """

    def __init__(
        self,
        num_envs: int = 1,
        config: EnvConfig | dict | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        **kwargs: Any,
    ):
        super().__init__(num_envs, config, autoreset_mode, max_episode_steps, kwargs)

    def _episode_length(self) -> int:
        return self.n_waypoints

    def _action_shape(self) -> tuple[int, ...]:
        return (3,)

    def _init_group(self, g: _Group) -> None:
        g.planner = SequentialPlanner(g.cost, g.problem, g.scenario, g.rows.size, self.config.move_scale)

    def _reset_group_rows(self, g: _Group, local: Local) -> None:
        g.planner.reset(local)

    def _step_group(self, g: _Group, rows: np.ndarray, local: Local, actions: np.ndarray) -> GroupStep:
        p = g.planner
        res, reward = p.place(actions[:, None, :], local)
        k = p.step_index[local]
        done = k == self.n_waypoints
        obs = g.builder.build(p.position[local, 0], np.broadcast_to(g.goal, (rows.size, 3)), k / self.n_waypoints)
        return obs, reward[:, 0], done, res, k.copy(), p.waypoints[local, 0].copy()

    def _render_waypoints(self) -> list[np.ndarray]:
        out: dict[int, np.ndarray] = {}
        for g in self._groups:
            for j, r in enumerate(g.rows):
                out[int(r)] = g.planner.waypoints[j].copy()
        return [out[i] for i in range(self.num_envs)]
