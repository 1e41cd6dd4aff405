"""One stable-baselines3 training run: PPO, SAC or TD3 on a uavplan env (or any Gymnasium id).

``train(...)`` builds the vectorised env (Monitor on every copy; the three-UAV fleet through
SuperSuit), reads the hyperparameters from ``baselines/hyperparams/<algo>.yml``, logs to
CSV/TensorBoard (and stdout at ``verbose`` >= 1), and saves into ``out``:

- ``model.zip`` (``ALGO.load``), ``vecnormalize.npz`` (the observation statistics as arrays) when
  observations are normalised,
- ``run.json``: algo, env id, env kwargs, seed, timesteps, the exact hyperparameters, versions,
  wall time (what ``uavplan evaluate`` reads to rebuild the env),
- ``monitor/*.monitor.csv`` (SB3 Monitor format: r, l, t per episode), ``progress.csv``,
  TensorBoard event files, ``learning_curve.png``.

Determinism: with the same seed on CPU and the same torch thread count (``threads=1`` by
default), a run is repeatable: SB3 seeds Python, NumPy, torch and the env copies
(``tests/test_rl_train.py`` checks identical parameters and Monitor returns). Not covered: GPU
kernels (cuDNN/cuBLAS are not deterministic by default), a different
``torch.get_num_threads()`` (reductions change order), different torch/SB3 versions, and the
wall-clock column ``t`` of the Monitor files.
"""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from baselines.rl import zoo
from baselines.rl.zoo import ALGORITHMS

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv

__all__ = [
    "ALGORITHMS",
    "TrainResult",
    "is_fleet_id",
    "make_env",
    "make_model",
    "plot_learning_curve",
    "read_monitor",
    "set_numba_threads",
    "set_torch_threads",
    "train",
]


def is_fleet_id(env_id: str) -> bool:
    """True for the PettingZoo fleet ids (trained with the SuperSuit shared policy)."""
    from uavplan_env.registration import FLEET

    return env_id in FLEET.ids


@dataclass
class TrainResult:
    """What a finished run left behind. ``model`` is the trained SB3 model (in memory)."""

    model: Any
    out: Path | None
    algo: str
    env_id: str
    seed: int
    timesteps: int
    seconds: float
    hyperparams: dict[str, Any] = field(default_factory=dict)


def make_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    monitor_dir: str | Path | None = None,
    wrapper: Callable | None = None,
    normalize: bool | dict[str, Any] = False,
    gamma: float = 1.0,
):
    """The SB3 ``VecEnv`` for training: ``n_envs`` Monitor-wrapped copies seeded ``seed + i``
    (:func:`baselines.rl.vec.make_vec_env`).

    ``wrapper`` wraps every copy inside Monitor (e.g. an evaluation counter). For a fleet id,
    ``n_envs`` is the number of fleet copies and ``wrapper`` wraps the PettingZoo parallel env.
    ``normalize`` adds ``VecNormalize`` (True or a mapping of its kwargs; ``gamma`` is passed to it).
    """
    from baselines.cliargs import LIMITS
    from baselines.rl.vec import env_factories, make_vec_env

    if isinstance(n_envs, bool) or not 1 <= int(n_envs) <= LIMITS["n_envs"]:
        raise ValueError(f"n_envs must be an integer in [1, {LIMITS['n_envs']}] (LIMITS['n_envs']), got {n_envs}")
    fleet_size = (env_kwargs or {}).get("fleet_size")
    if is_fleet_id(env_id) and fleet_size is not None:
        # SuperSuit's per-agent vector env needs every agent in every step (its AssertionError otherwise)
        raise ValueError(
            f"fleet_size: got {fleet_size!r}; SB3 trains a fleet through SuperSuit, which needs "
            "every UAV in every step and has no per-agent mask; allowed: fleet_size None here (train a "
            "varying fleet with --algo mappo or ippo, or on FleetTorchEnv)"
        )
    return make_vec_env(
        env_factories(env_id, n_envs, env_kwargs, wrapper),
        is_fleet_id(env_id),
        seed,
        monitor_dir=monitor_dir,
        env_id=env_id,
        normalize=normalize,
        gamma=gamma,
    )


def set_torch_threads(threads: int | None) -> None:
    """Intra-op threads of torch AND of numba's parallel cost kernel (None: leave the defaults).

    One thread is the default everywhere here. The policies are small MLPs and RL scores one path
    per env step, where threads only add hand-off cost: measured on this 2-core machine under
    load, one single-path ``PathCost`` call took 24 ms with numba's 2 threads and 0.2 ms with 1,
    and SAC ran ~10x faster with one torch thread. One thread also keeps results independent of
    the thread count.
    """
    if threads is None:
        return
    if int(threads) < 1:
        raise ValueError(f"threads must be >= 1, got {threads!r}")
    import torch

    torch.set_num_threads(int(threads))
    set_numba_threads(int(threads))


def set_numba_threads(threads: int) -> None:
    """``numba.set_num_threads`` (capped at numba's maximum); nothing when numba is absent."""
    try:
        import numba
    except ImportError:  # the cost model falls back to numpy
        return
    most = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]  # numba.config fills itself at import
    numba.set_num_threads(max(1, min(int(threads), most)))


def make_model(
    algo: str, venv: VecEnv, hp: dict[str, Any], seed: int, device: str = "cpu", verbose: int = 0, fleet: bool = False
) -> BaseAlgorithm:
    """``ALGO(policy, venv, **kwargs)`` from a hyperparameter entry (see :mod:`baselines.rl.zoo`)."""
    special, kwargs = zoo.split_hyperparams(hp)
    algo = algo.lower()
    cls = ALGORITHMS()[algo]
    noise_type = special.get("noise_type")
    if noise_type is not None:
        if algo == "ppo":
            raise ValueError("noise_type applies to SAC/TD3 only, not PPO")
        from stable_baselines3.common.noise import (
            NormalActionNoise,
            OrnsteinUhlenbeckActionNoise,
        )

        shape = venv.action_space.shape
        assert shape is not None, "SAC/TD3 act in a Box"
        n = shape[-1]
        std = float(special.get("noise_std", 0.1))
        noises = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
        if noise_type not in noises:
            raise ValueError(f"noise_type {noise_type!r} is unknown; allowed: {', '.join(noises)}")
        kwargs["action_noise"] = noises[noise_type](mean=np.zeros(n), sigma=std * np.ones(n))
    # SuperSuit's vector env has no seed(): SB3's seed= would crash on it (see supersuit_fleet)
    return cls(
        special.get("policy", "MlpPolicy"), venv, seed=None if fleet else seed, device=device, verbose=verbose, **kwargs
    )


def logger_formats(log_formats: tuple[str, ...], verbose: int) -> list[str]:
    """SB3's logger outputs: ``log_formats`` without ``stdout`` at ``verbose`` 0 (SAC and TD3 dump a
    table every few episodes: hundreds for a short run), with it at ``verbose`` >= 1."""
    return [f for f in log_formats if f != "stdout" or verbose >= 1]


def train(
    algo: str,
    env_id: str,
    timesteps: int | None = None,
    seed: int = 0,
    out: str | Path | None = None,
    hyperparams: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    progress: bool = True,
    device: str = "cpu",
    verbose: int = 0,
    hyperparams_file: str | Path | None = None,
    wrapper: Callable | None = None,
    callbacks: list | None = None,
    log_formats: tuple[str, ...] = ("stdout", "csv", "tensorboard"),
    threads: int | None = 1,
) -> TrainResult:
    """Train ``algo`` on ``env_id`` for ``timesteps`` env steps (default: the YAML ``n_timesteps``).

    ``hyperparams`` override the YAML entry key by key; ``env_kwargs`` go to ``gym.make`` (or the
    fleet's ``parallel_env``). With ``out=None`` nothing is written (no logs, no model file).
    Raises ``ValueError`` for an unknown algo, ``timesteps < 1`` or a bad hyperparameter, and
    ``KeyError`` when the YAML has no entry for ``env_id``.
    """
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.utils import set_random_seed

    from baselines.rl.callbacks import TqdmCallback

    algo = algo.lower()
    if algo not in zoo.ALGOS:
        raise ValueError(f"unknown RL algorithm {algo!r}; allowed: {', '.join(zoo.ALGOS)}")
    hp = zoo.load_hyperparams(algo, env_id, hyperparams, path=hyperparams_file)
    n_steps_total = int(timesteps if timesteps is not None else hp.get("n_timesteps", 0))
    if n_steps_total < 1:
        raise ValueError(f"timesteps must be an integer >= 1, got {timesteps!r}")
    out_path = None if out is None else Path(out)
    if out_path is not None:
        out_path.mkdir(parents=True, exist_ok=True)
    fleet = is_fleet_id(env_id)
    set_torch_threads(threads)
    set_random_seed(int(seed))
    venv = make_env(
        env_id,
        int(hp.get("n_envs", 1)),
        int(seed),
        env_kwargs,
        monitor_dir=None if out_path is None else out_path / "monitor",
        wrapper=wrapper,
        normalize=hp.get("normalize", False),
        gamma=float(hp.get("gamma", 0.99)),
    )
    try:
        model = make_model(algo, venv, hp, int(seed), device=device, verbose=verbose, fleet=fleet)
    except (TypeError, ValueError, AssertionError, RuntimeError, OverflowError) as exc:
        venv.close()  # SB3 and torch check the values themselves: name them as the user's hyperparameters
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"bad hyperparameters for {algo} on {env_id}: {first}") from None
    if out_path is not None:
        model.set_logger(configure(str(out_path), logger_formats(log_formats, verbose)))
    cbs = list(callbacks or [])
    if progress:
        cbs.append(TqdmCallback(n_steps_total, desc=f"{algo} {env_id}"))
    t0 = time.perf_counter()
    model.learn(total_timesteps=n_steps_total, callback=cbs or None, progress_bar=False)
    seconds = time.perf_counter() - t0
    result = TrainResult(model, out_path, algo, env_id, int(seed), int(model.num_timesteps), seconds, _jsonable(hp))
    if out_path is not None:
        model.save(out_path / "model.zip")
        from stable_baselines3.common.vec_env import VecNormalize

        from baselines.rl.vec import NORMALIZER_NPZ, save_normalizer

        if isinstance(model.get_env(), VecNormalize):  # arrays, not a pickle: loading runs no code
            save_normalizer(model.get_env(), out_path / NORMALIZER_NPZ)
        _write_run_json(out_path, result, env_kwargs, n_steps_total)
        try:
            plot_learning_curve(
                out_path / "monitor", out_path / "learning_curve.png", title=f"{algo.upper()} on {env_id}"
            )
        except ValueError:
            pass  # no finished episode to plot
    venv.close()
    return result


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (str, int, float, bool)) or obj is None:
        return obj
    if isinstance(obj, np.generic):
        return obj.item()
    return repr(obj)


def _write_run_json(out: Path, result: TrainResult, env_kwargs: dict | None, requested: int) -> None:
    import stable_baselines3
    import torch

    info = {
        "algo": result.algo,
        "env_id": result.env_id,
        "env_kwargs": _jsonable(env_kwargs or {}),
        "seed": result.seed,
        "timesteps_requested": requested,
        "timesteps": result.timesteps,
        "seconds": round(result.seconds, 3),
        "hyperparams": result.hyperparams,
        "normalize": bool(result.hyperparams.get("normalize", False)),
        "versions": {
            "python": platform.python_version(),
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "gymnasium": gym.__version__,
            "numpy": np.__version__,
            "torch_threads": torch.get_num_threads(),
        },
    }
    (out / "run.json").write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")


def read_monitor(monitor_dir: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(timesteps, returns)`` from every ``*.monitor.csv`` in ``monitor_dir``, in wall-clock order.

    ``timesteps[i]`` is the total of episode lengths up to and including episode ``i`` over all
    copies (SB3's ``ts2xy(..., "timesteps")`` without needing pandas).
    """
    import csv

    rows: list[tuple[float, float, int]] = []  # (t, r, l) of each episode
    for f in sorted(Path(monitor_dir).glob("*monitor.csv")):
        with open(f, encoding="utf-8") as fh:
            first = fh.readline()
            if not first.startswith("#"):
                fh.seek(0)
            rows.extend((float(r["t"]), float(r["r"]), int(r["l"])) for r in csv.DictReader(fh))
    rows.sort(key=lambda r: r[0])
    if not rows:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    _, ret, length = (np.array(c) for c in zip(*rows, strict=True))
    return np.cumsum(length), ret


def set_return_axis(ax: Any, y: np.ndarray) -> None:
    """The y axis of episode returns: symlog when they span more than a decade (feasible paths
    ~-1e2 and penalised ones ~-1e4 both visible), with ticks at 1, 2 and 5 of each decade written
    as plain numbers (``-200``, not ``-2x10^2``; matplotlib's default labels one tick per decade,
    often a single one); linear otherwise."""
    from matplotlib.ticker import FuncFormatter, SymmetricalLogLocator

    a = np.abs(y[np.isfinite(y)])
    if a.size == 0 or a.max() <= 10 * max(a.min(), 1.0):
        return  # within a decade: matplotlib's linear ticks are readable
    ax.set_yscale("symlog", linthresh=100.0)
    ax.yaxis.set_major_locator(SymmetricalLogLocator(base=10, linthresh=100.0, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:,.0f}"))
    ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))


def plot_learning_curve(monitor_dir: str | Path, png: str | Path, title: str = "", window: int = 50) -> Path:
    """Episode return (= -cost) against env steps from SB3 Monitor CSVs, with a rolling median over ``window``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, y = read_monitor(monitor_dir)
    if len(y) == 0:
        raise ValueError(f"no finished episodes in {monitor_dir}")
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=110)
    ax.plot(x, y, ".", ms=2, alpha=0.3, label="episode")
    if len(y) >= window:  # a rolling median: one penalised episode (~-1e4) would swamp a mean
        med = np.median(np.lib.stride_tricks.sliding_window_view(y, window), axis=1)
        ax.plot(x[window - 1 :], med, lw=1.5, label=f"median of {window}")
    set_return_axis(ax, y)
    ax.set_xlabel("env steps")
    ax.set_ylabel("episode return (= -cost)")
    ax.set_title(title)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
    return Path(png)
