"""``uavplan bench versus``: metaheuristics and RL baselines at equal budgets of cost evaluations.

For each scenario (task) and run, every agent gets the same ``--budget`` of cost evaluations on the
same instance, counted by the env wrappers of :mod:`baselines.rl.ledger` (never by the agent):

* a metaheuristic (``sdscho``, ``pso``, ...): one one-shot env step per candidate, a population per
  native-vector-env step; the optimizer's ``max_evals`` is the budget;
* an RL baseline (``ppo``, ``sac``, ``td3`` on the one-shot env; ``ppo-seq``, ``sac-seq``,
  ``td3-seq`` on the sequential env, where each step, one waypoint, computes the potential Phi,
  the cost of a complete path, once and so counts one evaluation; a full episode is
  ``n_waypoints`` evaluations and only its final path enters the best-so-far record; on a fleet
  scenario one step of the PettingZoo fleet env, all UAVs at once, is one evaluation): it trains
  on counted envs until the next vector step would overrun the budget;
* a classical planner (``rrtstar``, ``informed-rrtstar``, ``bitstar``, ``prmstar``, ``astar``;
  :mod:`baselines.planners`, extra ``ompl``): its budget is wall time, ``--time-limit`` seconds
  per UAV (``--objective``, ``--resolution``, ``--margin`` as for ``uavplan plan``); it plans with
  the world's validity queries, spends one evaluation on its polyline's waypoint fit and flies it
  (``polyline_cost`` / ``polyline_feasible``: the polyline's own score);
* a hybrid ``PLANNER+OPTIMIZER`` (``rrtstar+cmaes``, :mod:`baselines.planners.hybrid`): the
  planner's wall time (``planner_seconds``), then the whole evaluation budget refining its fit
* your own agent: ``--agents my_module:MyAgent`` (see ``baselines.rl.agents`` for the protocol).

Every agent finally flies its best path in the sequential env; ``flown_return`` is checked against
``-PathCost`` of the flown waypoints (``gap``). ``best`` is the lowest cost among the paths the
agent evaluated within its budget (the fixed-budget view); ``curve`` (in ``runs/``) is the
best-so-far cost after each evaluation 1..budget.

Metaheuristics search the world box of the decision vector (the space their published constants
are tuned in) and, unless ``--iterations`` is given, run ``max_iter`` = one more than the largest
count whose full run fits the budget, so the budget binds and iteration schedules (PSO's inertia,
AOA's MOA/MOP, SCHO's phases) run to within one iteration of their end.

Generalisation (``--heldout N``, default 5): RL agents train a second time, with the same budget,
on procedural scenarios (``randomize=True``) and fly their greedy policy zero-shot on N held-out
procedural scenarios (reset seeds ``2**31 + i``, outside the 31-bit range training seeds come
from; of ``--difficulty`` and ``--kind``: mountain, city, suburb or ridge, ``uavplan_env.random_scenario``); metaheuristics, which cannot transfer, search each held-out scenario afresh with the full
budget. Both report the mean re-scored cost and the feasibility rate there.

Extra columns: ``budget``, ``kind`` (metaheuristic | rl | custom), ``interface``, ``n_uav``,
``feasible`` (the flown path), ``best_feasible``, ``flown_cost``, ``flown_return``, ``gap``,
``paths`` (finished paths evaluated), ``feasible_paths``, ``policy_cost``, ``policy_feasible``
(RL: the trained policy's own greedy path, flown after the budget), ``heldout_cost``,
``heldout_feasible``, ``heldout_mode``, ``learning_curve`` (median cost of the paths finished in
each of 20 equal evaluation windows, space-separated).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, cast

import numpy as np

from baselines.bench.runner import Plan, common_fingerprint, make_specs
from baselines.bench.spec import BenchError, RunOutcome, RunSpec

NAME = "versus"
HELP = "metaheuristics vs RL baselines at equal budgets of cost evaluations"
#: help texts of the common options whose defaults this benchmark changes (add_arguments)
COMMON_HELP = {
    "runs": "independent runs per (scenario, agent) (default 3)",
    "iterations": "metaheuristics' main-loop iterations (default: matched to --budget, so that the schedule "
    "spends it; optimizers.budget.matched_max_iter)",
}
DEFAULT_SCENARIOS = ["paper-single"]
DEFAULT_AGENTS = ["sdscho", "pso", "ppo", "sac"]
HELDOUT_SEED0 = 2**31
WINDOWS = 20
EXTRA_COLUMNS = [
    "budget",
    "kind",
    "interface",
    "n_uav",
    "feasible",
    "best_feasible",
    "flown_cost",
    "flown_return",
    "gap",
    "paths",
    "feasible_paths",
    "policy_cost",
    "policy_feasible",
    "heldout_cost",
    "heldout_feasible",
    "heldout_mode",
    "learning_curve",
    "polyline_cost",
    "polyline_feasible",
    "planner_seconds",
]

__all__ = ["EXTRA_COLUMNS", "HELP", "NAME", "add_arguments", "execute", "parse_agents", "plan", "report"]


def add_arguments(p: Any) -> None:
    from baselines.bench.cli import LIMITS, bounded_int, nonnegative_int

    p.add_argument(
        "--budget",
        type=bounded_int("budget"),
        default=3000,
        help=f"cost evaluations per agent and run, at most {LIMITS['budget']:,} (default 3000)",
    )
    p.add_argument(
        "--agents",
        default=None,
        help="comma list of agents: optimizer names (sdscho, pso, ...), RL baselines (ppo, sac, td3, "
        "ppo-seq, sac-seq, td3-seq) or module:attr of your own; overrides --algorithms "
        f"(default {','.join(DEFAULT_AGENTS)})",
    )
    p.add_argument(
        "--scenarios",
        default=None,
        help=f"comma list of built-in scenario names or TOML paths (default {','.join(DEFAULT_SCENARIOS)})",
    )
    p.add_argument(
        "--heldout",
        type=nonnegative_int,
        default=5,
        help="held-out procedural scenarios for the generalisation columns (0: skip; default 5)",
    )
    p.add_argument(
        "--difficulty",
        choices=("easy", "medium", "hard"),
        default="easy",
        help="difficulty of the procedural scenarios (default easy)",
    )
    p.add_argument(
        "--kind",
        choices=("mountain", "city", "suburb", "ridge"),
        default="mountain",
        help="kind of the procedural scenarios (uavplan_env.random_scenario; default mountain)",
    )
    p.add_argument(
        "--hyperparams",
        nargs="*",
        metavar="[ALGO.]KEY=VALUE",
        default=None,
        help="override the RL hyperparameter YAML: KEY=VALUE for every RL agent, ALGO.KEY=VALUE for one "
        "(e.g. 'policy_kwargs={net_arch: [32]}' sac.learning_starts=100)",
    )
    from baselines.bench.planning import add_planner_arguments

    add_planner_arguments(p, "classical planners (baselines.planners, extra ompl): their budget is wall time")
    # iterations=None: each metaheuristic's max_iter is matched to the budget (optimizers.budget.matched_max_iter)
    p.set_defaults(runs=3, iterations=None)
    from baselines.bench.flight import add_fly_arguments

    add_fly_arguments(p)


def parse_agents(text: str | None) -> list[str]:
    """Validated agent labels (BenchError naming the bad one)."""
    import optimizers
    from baselines import planners
    from baselines.rl.agents import RL_AGENTS

    allowed = optimizers.available() + list(RL_AGENTS) + planners.available()
    raw = [a.strip() for a in (text.split(",") if text is not None else DEFAULT_AGENTS) if a.strip()]
    if not raw:
        raise BenchError("--agents is empty")
    out: list[str] = []
    for a in raw:
        if a.lower() in allowed:
            a = a.lower()
        elif "+" in a:  # a hybrid PLANNER+OPTIMIZER (baselines.planners.hybrid)
            from baselines.planners.hybrid import check_hybrid

            try:
                check_hybrid(a)
            except ValueError as exc:
                raise BenchError(f"--agents: {str(exc).removeprefix('algorithm: ')}") from None
            a = a.lower()
        elif planners.is_planner(a.lower()):
            raise BenchError(
                f"--agents: planner {a!r} needs {planners.PLANNERS[a.lower()]}: pip install 'uavplan[ompl]'"
            )
        elif ":" in a:
            from baselines.rl.agents import import_attr

            try:
                factory = import_attr(a)
            except (ImportError, AttributeError) as exc:
                raise BenchError(f"--agents: cannot import {a!r} ({exc})") from None
            if not callable(factory):
                raise BenchError(
                    f"--agents: {a!r} is a {type(factory).__name__}, not a class or factory; allowed: "
                    "module:attr naming a class (or function) that takes budget= and returns an agent "
                    "with name, budget and solve(arena, seed)"
                )
            from baselines.rl.agents import Agent

            try:  # the user's own constructor, tried once here so a mistake is one line before any run
                agent = factory(budget=1)
            except Exception as exc:  # noqa: BLE001 - any error of the user's code is reported as theirs
                raise BenchError(
                    f"--agents: {a}(budget=...) failed ({type(exc).__name__}: {exc}); allowed: a class "
                    "or function that takes budget= and returns an agent"
                ) from None
            if not isinstance(agent, Agent):
                raise BenchError(
                    f"--agents: {a}(budget=...) returned a {type(agent).__name__}, not an agent; "
                    "allowed: an object with name, budget and solve(arena, seed)"
                )
        else:
            raise BenchError(f"unknown agent {a!r}; valid: {', '.join(allowed)} or module:attr of your own agent")
        if a not in out:
            out.append(a)
    return out


def _kind(label: str) -> tuple[str, str]:
    import optimizers
    from baselines.rl.agents import RL_AGENTS

    if label in optimizers.available():
        return "metaheuristic", "oneshot"
    if label in RL_AGENTS:
        return "rl", "sequential" if label.endswith("-seq") else "oneshot"
    from baselines import planners

    if planners.is_planner(label):
        return "planner", "oneshot"
    if "+" in label:
        return "hybrid", "oneshot"
    return "custom", ""


def plan(args: Any) -> Plan:
    from baselines.bench.planning import parse_scenarios
    from baselines.bench.tasks import check_algorithms
    from baselines.rl.cli_train import parse_pairs

    agents = parse_agents(args.agents if args.agents is not None else args.algorithms)
    check_algorithms([a for a in agents if _kind(a)[0] == "metaheuristic"])
    if any(_kind(a)[0] == "rl" for a in agents):
        try:
            import stable_baselines3  # noqa: F401
        except ImportError:
            raise BenchError("RL agents need stable-baselines3: pip install 'uavplan[rl]'") from None
    scenarios, paths = parse_scenarios(args.scenarios, DEFAULT_SCENARIOS)
    try:
        overrides = _scoped_overrides(parse_pairs(args.hyperparams, "--hyperparams"))
    except SystemExit as exc:
        raise BenchError(str(exc)) from None
    from baselines.rl import zoo

    for label in (a for a in agents if _kind(a)[0] == "rl"):  # a typo fails now, not after the first runs
        try:
            zoo.check_keys(label.split("-")[0], _overrides_for(label, overrides) or {})
        except ValueError as exc:
            raise BenchError(f"--hyperparams: {exc}") from None
    from baselines.bench.planning import planner_options

    planner_names = [a for a in agents if _kind(a)[0] in ("planner", "hybrid")]
    popts = planner_options(args, planner_names, [paths.get(s, s) for s in scenarios]) if planner_names else {}
    from baselines.bench.flight import FLY_COLUMNS, fly_options

    fly = fly_options(args)
    specs, skipped = [], []
    for sc in scenarios:
        options = {
            **({"fly": fly} if fly else {}),
            "budget": args.budget,
            "pop_size": args.pop_size,
            "iterations": args.iterations,
            "scenario": paths.get(sc, sc),
            "heldout": args.heldout,
            "difficulty": args.difficulty,
            **({"world_kind": args.kind} if args.kind != "mountain" else {}),  # the default keeps stored runs' identity
            "hyperparams": overrides,
            **({"planner": popts} if popts else {}),
        }
        usable = [a for a in agents if _applicable(a, paths.get(sc, sc))]
        skipped += [f"{a} on {sc}" for a in agents if a not in usable]
        specs += make_specs(__name__, NAME, args.seed, [sc], usable, args.runs, options)
    if not specs:
        raise BenchError(f"no agent applies to these scenarios ({', '.join(skipped)}): no YAML hyperparameters")
    fingerprint = {
        **common_fingerprint(args),
        "budget": args.budget,
        "scenarios": scenarios,
        "agents": agents,
        "heldout": args.heldout,
        "difficulty": args.difficulty,
        **({"world_kind": args.kind} if args.kind != "mountain" else {}),
        "hyperparams": overrides,
        "skipped": skipped,
        **({"planner": popts} if popts else {}),
        **({"fly": fly} if fly else {}),  # only with --fly: other sweeps keep their fingerprints
    }
    return Plan(specs, fingerprint, EXTRA_COLUMNS + (FLY_COLUMNS if fly else []))


def _applicable(label: str, scenario: str) -> bool:
    """RL agents need a YAML entry for the env id they would train on (e.g. SAC has none for the fleet)."""
    kind, interface = _kind(label)
    if kind != "rl":
        return True
    import uavplan_env as ue
    from baselines.rl import zoo
    from baselines.rl.arena import FLEET, SINGLE

    fam = SINGLE if int(np.asarray(ue.load_scenario(scenario).starts).shape[0]) == 1 else FLEET
    env_id = fam.oneshot if interface == "oneshot" else fam.sequential
    try:
        zoo.load_hyperparams(label.split("-")[0], env_id)
    except KeyError:
        return False
    return True


def _scoped_overrides(pairs: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``{"n_steps": 8, "sac.learning_starts": 10}`` -> ``{"*": {"n_steps": 8}, "sac": {"learning_starts": 10}}``."""
    from baselines.rl.zoo import ALGOS

    out: dict[str, dict[str, Any]] = {}
    for key, value in pairs.items():
        scope, dot, name = key.partition(".")
        if dot and scope.lower() in ALGOS:
            out.setdefault(scope.lower(), {})[name] = value
        else:
            out.setdefault("*", {})[key] = value
    return out


def _overrides_for(label: str, scoped: dict[str, dict[str, Any]]) -> dict[str, Any] | None:
    algo = label.split("-")[0]
    merged = {**scoped.get("*", {}), **scoped.get(algo, {})}
    return merged or None


def _seed32(seed: int) -> int:
    """SB3/torch/NumPy legacy seeding wants < 2**32; every agent of a run gets this one seed."""
    return int(seed) % (2**31)


def _learning_curve(episode_costs: np.ndarray, budget: int) -> str:
    """Median cost of the paths finished in each of WINDOWS equal evaluation windows ("nan" if none)."""
    edges = np.linspace(0, budget, WINDOWS + 1)
    at, cost = episode_costs[:, 0], episode_costs[:, 1]
    win = np.clip(np.searchsorted(edges, at, side="left") - 1, 0, WINDOWS - 1)
    out = []
    for w in range(WINDOWS):  # 20 windows, not a hot path
        c = cost[win == w]
        out.append(f"{np.median(c):.6g}" if c.size else "nan")
    return " ".join(out)


def _env_id(spec: RunSpec) -> tuple[str, Any, int]:
    import uavplan_env as ue
    from baselines.rl.arena import FLEET, SINGLE

    sc = ue.load_scenario(spec.options.get("scenario", spec.task))
    n_uav = int(np.asarray(sc.starts).shape[0])
    return (SINGLE.sequential if n_uav == 1 else FLEET.sequential), sc, n_uav


def execute(spec: RunSpec) -> RunOutcome:
    """One agent on one scenario (in a worker): the budgeted search, the flight, the held-out columns."""
    from baselines.rl.agents import (
        MetaheuristicAgent,
        SB3Agent,
        heldout_scenarios,
        make_agent,
        play,
    )
    from baselines.rl.train import set_numba_threads

    set_numba_threads(1)  # one worker per core: the parallel cost kernel would only contend (see set_torch_threads)
    o = spec.options
    budget = int(o["budget"])
    env_id, sc, n_uav = _env_id(spec)
    seed = _seed32(spec.seed)
    hp = _overrides_for(spec.algorithm, o.get("hyperparams") or {})
    iters = o.get("iterations")
    agent = make_agent(
        spec.algorithm,
        budget,
        pop_size=int(o["pop_size"]),
        max_iter=None if iters is None else int(iters),
        hyperparams=hp,
        planner=o.get("planner"),
    )
    res = play(agent, env_id, seed=seed, scenario=sc)
    kind, interface = _kind(spec.algorithm)
    fl = res.flight
    extra: dict[str, Any] = {
        "budget": budget,
        "kind": kind,
        "interface": interface or getattr(agent, "interface", ""),
        "n_uav": n_uav,
        "feasible": bool(fl.feasible),
        "best_feasible": "" if res.best_feasible is None else bool(res.best_feasible),
        "flown_cost": fl.cost,
        "flown_return": fl.return_,
        "gap": fl.gap,
        "paths": res.finished_paths,
        "feasible_paths": res.feasible_paths,
        "policy_cost": res.extra.get("policy_cost", ""),
        "policy_feasible": res.extra.get("policy_feasible", ""),
        "heldout_cost": "",
        "heldout_feasible": "",
        "heldout_mode": "",
        "learning_curve": _learning_curve(res.episode_costs, budget),
        "polyline_cost": res.extra.get("polyline_cost", ""),
        "polyline_feasible": res.extra.get("polyline_feasible", ""),
        "planner_seconds": res.extra.get("planning_seconds", ""),
    }
    n_held = int(o.get("heldout", 0))
    if n_held:
        seeds = [HELDOUT_SEED0 + i for i in range(n_held)]
        world_kind = o.get("world_kind", "mountain")
        kw = {"n_waypoints": int(sc.n_waypoints), **({"kind": world_kind} if world_kind != "mountain" else {})}
        if isinstance(agent, SB3Agent):
            fresh = cast(SB3Agent, make_agent(spec.algorithm, budget, hyperparams=hp))  # the same kind as agent
            g = fresh.generalise(env_id, seed, seeds, env_kwargs=kw, difficulty=o.get("difficulty", "easy"))
            costs, feas, mode = g["costs"], g["feasible"], "zero-shot policy"
        elif isinstance(agent, MetaheuristicAgent):
            scs = heldout_scenarios(env_id, seeds, env_kwargs=kw, difficulty=o.get("difficulty", "easy"))
            runs = [
                play(
                    MetaheuristicAgent(agent.algorithm, budget, pop_size=agent.pop_size, max_iter=agent.max_iter),
                    env_id,
                    seed=seed,
                    scenario=s,
                )
                for s in scs
            ]
            costs = np.array([r.flight.cost for r in runs])
            feas = np.array([r.flight.feasible for r in runs])
            mode = f"per-instance search, {budget} evals each"
        else:
            costs = None
        if costs is not None:
            extra.update(
                {"heldout_cost": float(np.mean(costs)), "heldout_feasible": float(np.mean(feas)), "heldout_mode": mode}
            )
    if "fly" in o:  # the path the arena flew, by RotorPy's quadrotor
        from baselines.bench.flight import fly_extras

        W = np.asarray(fl.waypoints, dtype=float).reshape(int(n_uav), -1, 3)
        extra.update(fly_extras(sc, o["fly"], waypoints=W))
    iterations = int(res.extra.get("iterations", res.extra.get("updates", 0)))
    x = np.asarray(fl.waypoints, dtype=float).reshape(-1)  # PlanningProblem layout of the flown path
    return RunOutcome(
        best=float(res.best),
        evaluations=int(res.evaluations),
        iterations=iterations,
        seconds=float(res.seconds),
        curve=np.asarray(res.curve, dtype=float),
        x=x,
        extra=extra,
    )


# --------------------------------------------------------------------------- report
def _num(rows: list[dict[str, str]], col: str) -> np.ndarray:
    vals = []
    for r in rows:
        try:
            vals.append(float(r[col]))
        except (KeyError, ValueError):
            vals.append(np.nan)
    return np.array(vals, dtype=float)


@contextmanager
def _cost_figure(path: Path, title: str, ylabel: str) -> Iterator[Any]:
    """Axes to draw cost-vs-evaluations lines on; afterwards log y, labels, grid and legend, saved to ``path``."""
    from baselines.bench.report import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    yield ax
    ax.set_yscale("log")
    ax.set_xlabel("cost evaluations")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _plot_fixed_budget(path: Path, title: str, curves: dict[str, np.ndarray]) -> None:
    with _cost_figure(path, title, "best-so-far path cost (median, IQR)") as ax:
        for name, C in curves.items():
            C = np.where(np.isfinite(C), C, np.nan)  # +inf before an agent's first finished path
            ev = np.arange(1, C.shape[1] + 1)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns before the first path
                med = np.nanmedian(C, axis=0)
                lo, hi = np.nanpercentile(C, 25, axis=0), np.nanpercentile(C, 75, axis=0)
            (line,) = ax.plot(ev, med, lw=1.4, label=name)
            if C.shape[0] > 1:
                ax.fill_between(ev, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
        ax.set_xscale("log")


def _plot_learning(path: Path, title: str, curves: dict[str, np.ndarray], budget: int) -> None:
    with _cost_figure(path, title, "median cost of the paths evaluated in the window") as ax:
        mid = (np.arange(WINDOWS) + 0.5) * budget / WINDOWS
        for name, M in curves.items():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # windows in which no path finished
                med = np.nanmedian(M, axis=0)
            ax.plot(mid, med, marker=".", lw=1.2, label=name)


def report(out: Path, rows: list[dict[str, str]], meta: dict[str, Any]) -> str:
    from baselines.bench.report import curves_of, fmt, group, md_table, ordered
    from baselines.bench.summaries import file_slug, header

    fp = meta["fingerprint"]
    text = header("bench versus: metaheuristics vs RL at equal budgets of cost evaluations", meta, rows)
    budget = int(fp.get("budget", 0))
    text += (
        f"Budget: **{budget} cost evaluations per agent and run**, counted by the env wrappers "
        "(one-shot step = 1; sequential step = 1, a full episode = n_waypoints). `best` = lowest cost "
        "among the paths the agent evaluated; `flown` = that path flown again (one-shot agents: its own action "
        "in the one-shot env, so it is the evaluated path to the bit; sequential agents: its moves replayed "
        "in the sequential env), re-scored with PathCost (`max |gap|` = max |return + cost|). RL `policy` = the "
        "trained policy's own greedy path (flown after the budget). `held-out`: RL zero-shot on "
        f"{fp.get('heldout', 0)} unseen procedural scenarios ({fp.get('difficulty', 'easy')}) after training "
        "on procedural scenarios with the same budget; metaheuristics search each one afresh with the full "
        "budget.\n\n"
    )
    agent_order = list(fp.get("agents", []))
    if fp.get("skipped"):
        text += (
            "Not run (no hyperparameters in `baselines/hyperparams/` for that env family): "
            + ", ".join(fp["skipped"])
            + ".\n\n"
        )
    for (task,), trows in group(rows, "task").items():
        text += f"## {task}\n\n"
        by_agent = group(trows, "algorithm")
        names = ordered([k[0] for k in by_agent], agent_order)
        table, fixed = [], []
        curves, learn = {}, {}
        checkpoints = sorted({max(1, round(budget * f)) for f in (0.01, 0.1, 1 / 3, 1.0)}) if budget else []
        for name in names:
            rs = by_agent[(name,)]
            best = _num(rs, "best")
            pol = _num(rs, "policy_cost")
            held = _num(rs, "heldout_cost")
            heldf = _num(rs, "heldout_feasible")
            ev = _num(rs, "evaluations")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                table.append(
                    [
                        name,
                        rs[0].get("kind", ""),
                        rs[0].get("interface", ""),
                        len(rs),
                        f"{int(np.nanmax(ev))} / {rs[0].get('budget', '')}",
                        fmt(np.nanmin(best)),
                        fmt(np.nanmean(best)),
                        fmt(np.nanmax(best)),
                        f"{np.nanmean(_num(rs, 'feasible')):.0%}",
                        fmt(np.nanmax(np.abs(_num(rs, "gap"))), 2),
                        fmt(np.nanmean(pol)) if np.isfinite(pol).any() else "",
                        fmt(np.nanmean(held)) if np.isfinite(held).any() else "",
                        f"{np.nanmean(heldf):.0%}" if np.isfinite(heldf).any() else "",
                        fmt(np.nanmean(_num(rs, "seconds")), 3),
                    ]
                )
            curves[name] = curves_of(out, rs)
            C = curves[name]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                fixed.append(
                    [name]
                    + [
                        fmt(np.nanmedian(np.where(np.isfinite(C[:, c - 1]), C[:, c - 1], np.nan)))
                        if c <= C.shape[1]
                        else ""
                        for c in checkpoints
                    ]
                    + [f"{np.nansum(_num(rs, 'feasible_paths')) / max(np.nansum(_num(rs, 'paths')), 1):.1%}"]
                )
            learn[name] = np.array(
                [[float(v) for v in r.get("learning_curve", "").split()] or [np.nan] * WINDOWS for r in rs]
            )
        text += md_table(
            [
                "agent",
                "kind",
                "interface",
                "runs",
                "evals used / budget",
                "best (min)",
                "best (mean)",
                "best (max)",
                "flown feasible",
                "max abs gap",
                "policy cost (mean)",
                "held-out cost (mean)",
                "held-out feasible",
                "seconds (mean)",
            ],
            table,
        )
        text += (
            "\nFixed-budget view: median best-so-far cost after k evaluations (n/a: no finished path yet), "
            "and the share of all evaluated paths that were feasible.\n\n"
        )
        text += md_table(["agent"] + [f"k = {c}" for c in checkpoints] + ["feasible evaluated paths"], fixed)
        text += (
            "\nCost against wall time, every agent (the budget of a planner is wall time, of the others "
            "evaluations): median final cost of the flown path and median wall seconds of its run "
            "(`solve`, in the worker; the machine's load is in the header). Planners: the flown path is the "
            "waypoint fit of the polyline; `polyline` is the polyline's own cost.\n\n"
        )
        from baselines.planners.best_known import best_known

        f_best = best_known(task)
        wall = []
        for name in names:
            rs = by_agent[(name,)]
            poly = _num(rs, "polyline_cost")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                wall.append(
                    [
                        name,
                        rs[0].get("kind", ""),
                        fmt(np.nanmedian(_num(rs, "seconds")), 3),
                        fmt(np.nanmedian(_num(rs, "flown_cost"))),
                        f"{np.nanmean(_num(rs, 'feasible')):.0%}",
                        fmt(np.nanmedian(poly)) if np.isfinite(poly).any() else "",
                        f"{int(np.nanmax(_num(rs, 'evaluations')))}",
                    ]
                    + ([fmt(np.nanmedian(_num(rs, "flown_cost")) - f_best)] if f_best is not None else [])
                )
        text += md_table(
            [
                "agent",
                "kind",
                "wall s (median)",
                "flown cost (median)",
                "flown feasible",
                "polyline cost (median)",
                "evaluations",
            ]
            + ([f"flown - f_best ({fmt(f_best)}, docs/data/best-known)"] if f_best is not None else []),
            wall,
        )
        slug = file_slug(task)
        if meta.get("figures", True):
            png = f"versus_{slug}_cost_vs_evals.png"
            _plot_fixed_budget(out / png, f"{task}: best-so-far cost vs evaluations (budget {budget})", curves)
            lpng = f"versus_{slug}_learning.png"
            _plot_learning(out / lpng, f"{task}: cost of evaluated paths over the budget", learn, budget)
            text += f"\n![fixed-budget view]({png})\n\n![learning curves]({lpng})\n"
        text += "\n"
    from baselines.bench.flight import fly_section

    tasks = list(dict.fromkeys(r["task"] for r in rows))
    text += fly_section(rows, tasks, ordered(list({r["algorithm"] for r in rows}), list(fp.get("agents", []))))
    return text
