"""Agents that plan on an :class:`~baselines.rl.arena.Arena` under a budget of cost evaluations.

The agent protocol (all that ``uavplan bench versus`` needs from an agent)::

    class MyAgent:
        name: str                                   # the label in results.csv
        budget: int                                 # cost evaluations it may spend
        def solve(self, arena, seed: int) -> Flight:
            ...                                     # search with arena's counted envs,
            return arena.fly()                      # then fly the best path found

:func:`play` builds the arena (``Arena(env_id, agent.budget, scenario)``), calls ``solve``, checks
that the flight's return equals ``-cost`` of the flown path re-scored by ``PathCost`` and returns
an :class:`AgentResult` with the counts taken from the arena's ledger (never from the agent).

Built in:

* :class:`MetaheuristicAgent` (``"sdscho"``, ``"pso"``, ... any name of ``optimizers.available()``):
  ask/tell over the one-shot decision vector (searched in its world box, mapped onto the env's
  [-1, 1] actions); each ``ask()`` batch is one step of the native vector env (one batched cost
  call); the optimizer's ``max_evals`` is the budget.
* :class:`SB3Agent` (``"ppo"``, ``"sac"``, ``"td3"``; ``"ppo-seq"`` etc. train on the sequential
  env): trains on counted envs until the budget is spent, then flies the best path it evaluated
  while training; also reports the greedy policy's own path (``policy_cost``).
* :class:`PlannerAgent` (``"rrtstar"``, ``"informed-rrtstar"``, ``"bitstar"``, ``"prmstar"``,
  ``"astar"``, :mod:`baselines.planners`): its budget is wall time (``time_limit`` per UAV), not
  evaluations. It plans outside the arena (the planners check validity with
  :class:`uavplan_env.World`, never the cost), fits the polyline to the scenario's waypoints and
  spends ONE evaluation on that fit, which it then flies; the polyline's own cost and verdict go
  into the flight's extras (``polyline_cost``, ``polyline_feasible``, ``fit_feasible``).
* :class:`HybridAgent` (``"rrtstar+cmaes"``, any ``PLANNER+OPTIMIZER``,
  :mod:`baselines.planners.hybrid`): plans like a :class:`PlannerAgent` (wall time, reported as
  ``planning_seconds``), then spends the whole evaluation budget refining the fit with the
  optimizer started from it (``x0``), as a :class:`MetaheuristicAgent` does through the arena.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from baselines.rl.arena import Arena
from baselines.rl.rollout import Flight

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

    from optimizers.base import Optimizer

__all__ = [
    "RL_AGENTS",
    "Agent",
    "AgentResult",
    "MetaheuristicAgent",
    "PlannerAgent",
    "SB3Agent",
    "heldout_scenarios",
    "import_attr",
    "make_agent",
    "play",
]

RL_AGENTS = ("ppo", "sac", "td3", "ppo-seq", "sac-seq", "td3-seq")


def _check_budget(budget: Any) -> int:
    """``budget`` as an int; ValueError unless it is an integer >= 1."""
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise ValueError(f"budget must be an integer >= 1, got {budget!r}")
    return int(budget)


@runtime_checkable
class Agent(Protocol):
    """What ``versus`` runs: a named planner with a budget (see the module docstring)."""

    name: str
    budget: int

    def solve(self, arena: Arena, seed: int) -> Flight: ...


@dataclass
class AgentResult:
    """One agent on one instance. Counts come from the arena's ledger.

    ``evaluations``: charged cost evaluations (<= ``budget``); ``best``: lowest cost among the paths
    it evaluated; ``curve``: ``(budget,)`` best-so-far after each evaluation (+inf before the
    first finished path); ``flight``: the flown report; ``seconds``: wall time of ``solve``.
    """

    name: str
    budget: int
    evaluations: int
    best: float
    best_feasible: bool | None
    curve: np.ndarray
    flight: Flight
    seconds: float
    finished_paths: int
    feasible_paths: int
    episode_costs: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    extra: dict[str, Any] = field(default_factory=dict)


def play(
    agent: Agent,
    env_id: str,
    seed: int,
    scenario: Any = None,
    env_kwargs: dict[str, Any] | None = None,
    check_gap: float = 1e-9,
) -> AgentResult:
    """Run ``agent`` on one instance; verify its flight (return == -PathCost re-score, rel. ``check_gap``)."""
    if not isinstance(agent, Agent):
        raise TypeError(f"{agent!r} is not an agent: it needs `name`, `budget` and `solve(arena, seed)`")
    arena = Arena(env_id, int(agent.budget), scenario=scenario, env_kwargs=env_kwargs)
    t0 = time.perf_counter()
    try:
        flight = agent.solve(arena, int(seed))
    finally:
        arena.close()
    seconds = time.perf_counter() - t0
    if not isinstance(flight, Flight):
        raise TypeError(f"{agent.name}.solve must return the Flight of arena.fly(), got {type(flight).__name__}")
    if abs(flight.gap) > check_gap * max(1.0, abs(flight.cost)):
        raise AssertionError(
            f"{agent.name}: flown return {flight.return_!r} != -cost {flight.cost!r} (gap {flight.gap:.3e})"
        )
    led = arena.ledger
    return AgentResult(
        name=agent.name,
        budget=arena.budget,
        evaluations=led.spent,
        best=led.best,
        best_feasible=led.best_feasible,
        curve=led.best_at(np.arange(1, arena.budget + 1)),
        flight=flight,
        seconds=seconds,
        finished_paths=led.finished,
        feasible_paths=led.feasible_finished,
        episode_costs=np.asarray(led.episode_costs),
        extra=dict(flight.extra),
    )


class MetaheuristicAgent:
    """A population metaheuristic as an agent: ask/tell through the one-shot env.

    The optimizer searches the world box of the decision vector (the ``PlanningProblem`` bounds,
    ``arena.lower``/``arena.upper``), the space its published constants are tuned in (PSO's
    ``vmax = 6`` is in world units; in the env's normalised [-1, 1] space it would span three
    boxes), and every ``ask()`` batch is mapped onto one-shot actions (``arena.to_action``) and
    scored in ONE step of the native vector env. So a run equals the same optimizer on
    ``PlanningProblem.objective`` (``uavplan bench single``) up to the rounding of that affine
    round trip.

    Parameters
    ----------
    algorithm : str
        Any name of ``optimizers.available()``.
    budget : int >= 1
        Cost evaluations (the optimizer's ``max_evals``).
    pop_size : int, default 30
    max_iter : int, optional
        Main-loop iterations. Default: one more than fits the budget (:func:`optimizers.budget.matched_max_iter`), so
        the budget binds and
        iteration-scheduled constants (PSO's inertia w_max -> w_min, SCHO's phases, AOA's MOA/MOP)
        run (almost) their whole schedule within it instead of freezing near their start values.
        Algorithms without such a schedule (``schedule_by_iteration = False``: cmaes, pycma,
        ngopt) get ``max_iter = budget``, a cap that never binds before the budget.
    space : "world" (default) or "normalized"
        Search the world box, or the env's [-1, 1] action box directly.
    **params
        Algorithm constants passed to ``optimizers.create``.
    """

    def __init__(
        self,
        algorithm: str,
        budget: int,
        pop_size: int = 30,
        max_iter: int | None = None,
        space: str = "world",
        **params: Any,
    ) -> None:
        import optimizers

        self.algorithm = str(algorithm).lower()
        optimizers.get(self.algorithm)  # fail fast on an unknown name (ValueError listing the valid ones)
        _check_budget(budget)
        if space not in ("world", "normalized"):
            raise ValueError(f"space must be 'world' or 'normalized', got {space!r}")
        self.name = self.algorithm
        self.budget = int(budget)
        self.pop_size = int(pop_size)
        self.max_iter = None if max_iter is None else int(max_iter)
        self.space = space
        self.params = params
        self.optimizer: Optimizer | None = None  # the last solve's optimizer

    def solve(self, arena: Arena, seed: int) -> Flight:
        import optimizers

        world = self.space == "world"
        lo, hi = (arena.lower, arena.upper) if world else (-np.ones(arena.action_dim), np.ones(arena.action_dim))
        budget = min(self.budget, arena.remaining)
        # one iteration more than fits: the budget binds (every evaluation is used) and the
        # schedule ends within one iteration of its end
        if self.max_iter:
            max_iter = self.max_iter
        elif not optimizers.get(self.algorithm).schedule_by_iteration:
            max_iter = budget  # max_iter only caps the run (CMA-ES, pycma, NGOpt): the budget binds
        else:
            from optimizers.budget import matched_max_iter

            max_iter = 1 + matched_max_iter(self.algorithm, budget, self.pop_size, **self.params)
        opt = optimizers.create(
            self.algorithm,
            lo,
            hi,
            pop_size=self.pop_size,
            max_iter=max_iter,
            seed=seed,
            max_evals=budget,
            **self.params,
        )
        while not opt.done:
            X = opt.ask()
            opt.tell(arena.evaluate(arena.to_action(X) if world else X))
        self.optimizer = opt
        flight = arena.fly()
        flight.extra.update({"iterations": int(opt.nit), "optimizer_best": float(opt.best_f)})
        return flight


class SB3Agent:
    """A stable-baselines3 learner as an agent: it trains on the arena's counted envs.

    ``algo`` is ``ppo``, ``sac`` or ``td3``; ``interface`` ``"oneshot"`` (one step = one whole path
    = one evaluation) or ``"sequential"`` (one step per waypoint, each one evaluation). Training
    stops before the next vector step would overrun the budget (``BudgetCallback``); ``n_envs``
    is capped at the budget. Hyperparameters come from ``baselines/hyperparams/<algo>.yml`` for
    the env id trained on, with ``hyperparams`` merged on top.

    After training the agent flies the best path it evaluated (the fixed-budget answer); the
    trained policy's greedy path is flown too, after the budget, and reported as
    ``extra["policy_cost"]`` / ``extra["policy_feasible"]``.
    """

    def __init__(
        self,
        algo: str,
        budget: int,
        interface: str = "oneshot",
        hyperparams: dict[str, Any] | None = None,
        device: str = "cpu",
        name: str | None = None,
        threads: int | None = 1,
    ) -> None:
        from baselines.rl.zoo import ALGOS

        if algo.lower() not in ALGOS:
            raise ValueError(f"unknown RL algorithm {algo!r}; allowed: {', '.join(ALGOS)}")
        if interface not in ("oneshot", "sequential"):
            raise ValueError(f"interface must be 'oneshot' or 'sequential', got {interface!r}")
        _check_budget(budget)
        self.algo = algo.lower()
        self.budget = int(budget)
        self.interface = interface
        self.hyperparams = dict(hyperparams or {})
        self.device = device
        self.threads = threads
        self.name = name or (self.algo if interface == "oneshot" else f"{self.algo}-seq")
        self.model: BaseAlgorithm | None = None  # the last trained model
        self.rollouts = 0  # rollouts collected to the end in the last training (BudgetCallback.rollouts)

    def solve(self, arena: Arena, seed: int) -> Flight:
        fam = arena.family
        env_id = fam.id(self.interface)
        venv = self._learn(env_id, fam.fleet, arena.env_fn(self.interface), arena.ledger, seed)
        flight = arena.fly() if arena.ledger.best_waypoints is not None else None
        policy = self._policy_flight(arena, env_id, venv, seed)
        venv.close()
        if flight is None:  # the budget ended before any path finished (sequential, tiny budget)
            flight = policy
        flight.extra.update({"policy_cost": policy.cost, "policy_feasible": policy.feasible, "updates": self.rollouts})
        return flight

    def _learn(self, env_id: str, fleet: bool, make_env, ledger, seed: int):
        """Train ``self.model`` on counted envs from ``make_env`` until ``ledger`` is spent; returns the venv."""
        from stable_baselines3.common.utils import set_random_seed

        from baselines.rl import zoo
        from baselines.rl.callbacks import BudgetCallback
        from baselines.rl.train import make_model, set_torch_threads
        from baselines.rl.vec import make_vec_env

        set_torch_threads(self.threads)
        hp = zoo.load_hyperparams(self.algo, env_id, self.hyperparams)
        set_random_seed(int(seed))
        copies = max(1, min(int(hp.get("n_envs", 1)), int(ledger.remaining)))
        venv = make_vec_env(
            [make_env] * copies,
            fleet,
            int(seed),
            normalize=hp.get("normalize", False),
            gamma=float(hp.get("gamma", 1.0)),
        )
        evals_per_step = copies  # one fleet copy or one single-UAV copy = one evaluation per step
        self.model = make_model(self.algo, venv, hp, int(seed), device=self.device, fleet=fleet)
        steps_affordable = (int(ledger.remaining) // evals_per_step) * venv.num_envs
        stop = BudgetCallback(ledger, evals_per_step)
        if steps_affordable > 0:
            self.model.learn(total_timesteps=steps_affordable, callback=stop)
        self.rollouts = stop.rollouts
        return venv

    def generalise(
        self,
        env_id: str,
        seed: int,
        heldout_seeds: list[int],
        env_kwargs: dict[str, Any] | None = None,
        difficulty: str = "easy",
    ) -> dict[str, Any]:
        """Train on procedural scenarios (``randomize=True``) with this agent's budget, then fly the
        greedy policy zero-shot on the held-out scenarios ``reset(seed=s)``, ``s`` in ``heldout_seeds``.

        Returns ``{"costs": (n,), "feasible": (n,), "evaluations": int}`` (costs re-scored by PathCost).
        """
        from baselines.rl.evaluate import evaluate_policy
        from baselines.rl.ledger import CountingParallelWrapper, CountingWrapper, Ledger
        from uavplan_env.registration import family_of, make

        fam = family_of(env_id)
        train_id = fam.id(self.interface)
        kw = {**(env_kwargs or {}), "randomize": True, "difficulty": difficulty}
        ledger = Ledger(self.budget)
        counter = CountingParallelWrapper if fam.fleet else CountingWrapper

        def make_env():
            return counter(make(train_id, **kw), ledger)

        venv = self._learn(train_id, fam.fleet, make_env, ledger, seed)
        costs, feas = [], []
        norm = getattr(venv, "normalize_obs", None)
        for s in heldout_seeds:
            ep = evaluate_policy(self.model, train_id, episodes=1, seed=int(s), env_kwargs=kw, normalize_obs=norm)[0]
            costs.append(ep.cost)
            feas.append(bool(ep.feasible))
        venv.close()
        return {"costs": np.asarray(costs), "feasible": np.asarray(feas), "evaluations": ledger.spent}

    def _policy_flight(self, arena: Arena, env_id: str, venv, seed: int) -> Flight:
        """The greedy policy's path on the instance (uncounted, after the budget), flown and re-scored."""
        from baselines.rl.evaluate import evaluate_policy

        norm = getattr(venv, "normalize_obs", None)
        ep = evaluate_policy(
            self.model, env_id, episodes=1, seed=int(seed), env_kwargs=arena.env_kwargs, normalize_obs=norm
        )[0]
        w = np.asarray(ep.waypoints, dtype=np.float64)
        if self.interface == "oneshot":  # its one-shot path, flown in the sequential env like every answer
            return arena.fly(w, seed=seed)
        return Flight(ep.return_, w, ep.cost, bool(ep.feasible), ep.reason, dict(ep.cost_terms or {}), ep.length)


def heldout_scenarios(
    env_id: str, seeds: list[int], env_kwargs: dict[str, Any] | None = None, difficulty: str = "easy"
) -> list[Any]:
    """The procedural scenarios that ``reset(seed=s)`` draws with ``randomize=True`` (one per seed)."""
    from uavplan_env.registration import family_of, make

    env = make(family_of(env_id).oneshot, **{**(env_kwargs or {}), "randomize": True, "difficulty": difficulty})
    out = []
    for s in seeds:
        env.reset(seed=int(s))
        out.append(env.unwrapped.scenario)
    env.close()
    return out


def import_attr(spec: str) -> Any:
    """``"module:attr"`` -> the object; the current directory is searched too (``uavplan`` is a
    console script, whose ``sys.path`` does not hold it), so ``my_agents.py`` next to you works."""
    import importlib
    import os
    import sys

    module, _, attr = spec.partition(":")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module.split(".")[0] or os.getcwd() in sys.path:
            raise
        sys.path.insert(0, os.getcwd())  # before any worker starts, so spawned workers inherit it
        mod = importlib.import_module(module)
    try:
        return getattr(mod, attr)
    except AttributeError:
        raise AttributeError(f"module {module!r} has no attribute {attr!r}") from None


def _planner_settings(settings: dict[str, Any]) -> dict[str, Any]:
    """A planner agent's settings (``time_limit``, ``objective``, ``resolution``, ``margin``: as
    :func:`baselines.planners.plan`; the seed is the run's), checked and completed by
    :class:`baselines.planners.PlannerSettings`, where their defaults are written once."""
    import dataclasses

    from baselines import planners

    allowed = [f.name for f in dataclasses.fields(planners.PlannerSettings) if f.name != "seed"]
    unknown = sorted(set(settings) - set(allowed))
    if unknown:
        raise ValueError(f"planner settings: got {', '.join(unknown)}; allowed: {', '.join(allowed)}")
    checked = planners.PlannerSettings(**settings)  # fail fast on a bad setting
    return {name: getattr(checked, name) for name in allowed}


def _planner_extras(res: Any) -> dict[str, Any]:
    """What a planner agent's flight records of its :class:`baselines.planners.PlanResult`: the polyline's
    cost and verdict, the fit's verdict and the planning wall time."""
    return {
        "polyline_cost": float(res.cost.total[0]),
        "polyline_feasible": bool(res.feasible),
        "fit_feasible": bool(res.fit_cost.feasible[0]),
        "planning_seconds": res.seconds,
    }


class PlannerAgent:
    """A classical planner as an agent (module docstring). ``planner``: a name of
    ``baselines.planners.PLANNERS``; ``budget``: evaluations it may spend (it spends 1);
    ``settings``: ``time_limit`` (wall seconds per UAV), ``objective``, ``resolution``, ``margin``
    (:func:`_planner_settings`)."""

    def __init__(self, planner: str, budget: int, **settings: Any) -> None:
        from baselines import planners

        if not planners.is_planner(planner):
            raise ValueError(f"planner: got {planner!r}; allowed: {' | '.join(planners.PLANNERS)}")
        self.name = planner
        self.budget = _check_budget(budget)
        self.settings = _planner_settings(settings)
        self.interface = "oneshot"

    def solve(self, arena: Arena, seed: int) -> Flight:
        from baselines import planners

        res = planners.plan(self.name, arena.scenario, seed=int(seed), **self.settings)
        x = np.asarray(res.waypoints, dtype=np.float64).reshape(1, -1)  # the free layout of the one-shot env
        arena.evaluate(arena.to_action(np.clip(x, arena.lower, arena.upper)))
        flight = arena.fly()
        flight.extra.update(_planner_extras(res))
        return flight


class HybridAgent:
    """A planner's path refined by an optimizer (module docstring). ``name``: ``PLANNER+OPTIMIZER``;
    ``budget``: evaluations of the refinement; ``pop_size``: the optimizer's; ``settings``: the
    planner's, as :class:`PlannerAgent`. The refinement is :func:`baselines.planners.hybrid.refine_starts`
    (CMA-ES/pycma race the starts as in ``uavplan plan``, the others take them as their first rows)."""

    def __init__(self, name: str, budget: int, pop_size: int = 30, **settings: Any) -> None:
        from baselines.planners import hybrid

        self.planner, self.optimizer = hybrid.check_hybrid(name)
        self.name = name.lower()
        self.budget = _check_budget(budget)
        self.pop_size = int(pop_size)
        self.settings = _planner_settings(settings)
        self.interface = "oneshot"

    def solve(self, arena: Arena, seed: int) -> Flight:
        import uavplan_env as ue
        from baselines import planners
        from baselines.planners import hybrid

        res = planners.plan(self.planner, arena.scenario, seed=int(seed), **self.settings)
        prob = ue.PlanningProblem(arena.scenario, encoding="free")  # the arena's space: the waypoints, flat
        starts = hybrid.hybrid_starts(prob, res)  # the planner's fit, then the straight segment

        def evaluate(X: np.ndarray) -> np.ndarray:
            return arena.evaluate(arena.to_action(X))

        options = hybrid.RefineOptions(seed=seed, max_evals=min(self.budget, arena.remaining), pop_size=self.pop_size)
        out = hybrid.refine_starts(evaluate, arena.lower, arena.upper, starts, self.optimizer, options)
        flight = arena.fly()
        flight.extra.update({"iterations": int(out.nit), **_planner_extras(res)})
        return flight


def make_agent(
    name: str,
    budget: int,
    pop_size: int = 30,
    max_iter: int | None = None,
    hyperparams: dict[str, Any] | None = None,
    planner: dict[str, Any] | None = None,
) -> Agent:
    """An agent from a ``versus`` label: a metaheuristic name, an RL label or ``module:attr``.

    ``module:attr`` imports ``attr`` (a class or factory) and calls ``attr(budget=budget)``.
    """
    import optimizers
    from baselines import planners

    key = name.strip()
    if planners.is_planner(key.lower()):
        return PlannerAgent(key.lower(), budget, **(planner or {}))
    from baselines.planners.hybrid import is_hybrid

    if is_hybrid(key):
        return HybridAgent(key.lower(), budget, pop_size=pop_size, **(planner or {}))
    if key.lower() in optimizers.available():
        return MetaheuristicAgent(key.lower(), budget, pop_size=pop_size, max_iter=max_iter)
    if key.lower() in RL_AGENTS:
        algo, _, seq = key.lower().partition("-")
        return SB3Agent(algo, budget, "sequential" if seq else "oneshot", hyperparams=hyperparams)
    if ":" in key:
        factory = import_attr(key)
        agent = factory(budget=budget)
        if not isinstance(agent, Agent):
            raise TypeError(f"{key}(budget=...) did not return an agent (needs name, budget, solve(arena, seed))")
        return agent
    raise ValueError(
        f"unknown agent {name!r}; valid: {', '.join(optimizers.available() + list(RL_AGENTS))} "
        "or module:attr of your own agent"
    )
