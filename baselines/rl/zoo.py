"""Hyperparameters in rl-zoo3's format: ``baselines/hyperparams/<algo>.yml``, one entry per env id.

The files run in rl-zoo3 as they are (``tests/test_rl_zoo.py``)::

    python -m rl_zoo3.train --algo ppo --env uavplan/UAVPath-v0 --gym-packages uavplan_env \
        --conf-file baselines/hyperparams/ppo.yml

An entry::

    uavplan/UAVPathOneShot-v0:
      n_timesteps: 100000        # default --timesteps
      n_envs: 4                  # DummyVecEnv copies (fleet: fleet copies)
      policy: MlpPolicy
      gamma: 1.0                 # undiscounted: the return equals -cost
      learning_rate: lin_3e-4    # "lin_X": linear decay from X to 0 (rl-zoo3 convention)
      normalize: true            # VecNormalize (true, false or a mapping of its kwargs)
      policy_kwargs:             # a YAML mapping (rl-zoo3 passes a mapping through unchanged)
        net_arch: [64, 64]
      noise_type: normal         # SAC/TD3 only: normal | ornstein-uhlenbeck
      noise_std: 0.1

``n_timesteps``, ``n_envs``, ``policy``, ``normalize``, ``noise_type`` and ``noise_std`` are read by
the trainer; every other key goes to the algorithm's constructor unchanged. The files name no
classes (rl-zoo3 would need ``activation_fn`` as a class, not a string): they keep SB3's defaults
there. Our own loader also accepts ``activation_fn`` as a torch.nn name (``tanh``, ``relu``, ...)
in ``--hyperparams`` overrides and in files of your own. The fleet entries (PettingZoo ids) are
ours: rl-zoo3 cannot build those ids. The files are package data (versioned with the code), so a
result names the exact settings it was produced with.
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "ALGORITHMS",
    "ALGOS",
    "MAX_POLICY_WEIGHTS",
    "SPECIAL_KEYS",
    "check_keys",
    "check_net_arch",
    "hyperparams_path",
    "load_hyperparams",
    "parse_override",
    "split_hyperparams",
]

ALGOS = ("ppo", "sac", "td3")
# keys the trainer consumes itself (rl-zoo3 names); all others are algorithm constructor kwargs
SPECIAL_KEYS = ("n_timesteps", "n_envs", "policy", "normalize", "noise_type", "noise_std")
#: most weights a policy's ``net_arch`` may ask for (float32: 400 MB per network), counted between its
#: hidden layers plus :data:`MAX_IO_WIDTH` per hidden unit for the input and output layers
MAX_POLICY_WEIGHTS = 100_000_000
#: the input / output width :func:`check_net_arch` charges per hidden unit (the default observation
#: of every uavplan env is far narrower)
MAX_IO_WIDTH = 1024
_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU", "gelu": "GELU", "silu": "SiLU"}


def hyperparams_path(algo: str) -> Path:
    """Path of the packaged ``<algo>.yml`` (``algo`` in :data:`ALGOS`)."""
    algo = _check_algo(algo)
    return Path(str(resources.files("baselines") / "hyperparams" / f"{algo}.yml"))


def load_hyperparams(
    algo: str, env_id: str, overrides: dict[str, Any] | None = None, path: str | Path | None = None
) -> dict[str, Any]:
    """The entry for ``env_id`` in ``<algo>.yml`` (or ``path``), with ``overrides`` merged on top.

    Returns a fresh dict (safe to mutate). Raises ``KeyError`` naming the env ids the file has
    when ``env_id`` is missing, and ``ValueError`` for a malformed file or entry.
    """
    algo = _check_algo(algo)
    file = Path(path) if path is not None else hyperparams_path(algo)
    _check_file(file)
    try:
        with open(file, encoding="utf-8") as fh:
            table = yaml.safe_load(fh) or {}
    except (UnicodeDecodeError, yaml.YAMLError, RecursionError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"{file}: not a YAML file of hyperparameters ({first})") from None
    if not isinstance(table, dict):
        raise ValueError(f"{file}: expected a mapping of env id -> hyperparameters, got {type(table).__name__}")
    if env_id not in table:
        raise KeyError(f"{file.name} has no entry for env id {env_id!r}; entries: {', '.join(sorted(table))}")
    entry = table[env_id]
    if not isinstance(entry, dict):
        raise ValueError(f"{file.name}[{env_id!r}] must be a mapping, got {type(entry).__name__}")
    out = copy.deepcopy(entry)
    for key, value in (overrides or {}).items():
        if key == "policy_kwargs" and isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = {**out[key], **value}
        else:
            out[key] = value
    return out


#: largest hyperparameter file read (bytes)
MAX_FILE_BYTES = 1 << 20


def _check_file(file: Path) -> None:
    """A regular file of at most :data:`MAX_FILE_BYTES` (checked before opening: a FIFO would block)."""
    import os
    import stat

    try:
        st = os.stat(file)
    except OSError as exc:
        raise FileNotFoundError(f"hyperparameter file {str(file)!r}: {exc.strerror}; allowed: a YAML file") from None
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(
            f"hyperparameter file {str(file)!r} is not a regular file (a directory, FIFO or device); "
            "allowed: a YAML file"
        )
    if st.st_size > MAX_FILE_BYTES:
        raise ValueError(f"hyperparameter file {str(file)!r} is {st.st_size} bytes; allowed: at most {MAX_FILE_BYTES}")


def split_hyperparams(hp: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split an entry into ``(special, algo_kwargs)``; resolves ``lin_X`` and activation names.

    ``special`` holds :data:`SPECIAL_KEYS` present in ``hp``; ``algo_kwargs`` is ready for
    ``PPO(policy, env, **algo_kwargs)`` (torch is imported here, only when an activation is named).
    """
    special = {k: hp[k] for k in SPECIAL_KEYS if k in hp}
    kwargs = {k: v for k, v in hp.items() if k not in SPECIAL_KEYS}
    for key in ("learning_rate", "clip_range"):
        value = kwargs.get(key)
        if isinstance(value, str):
            kwargs[key] = _schedule(key, value)
    pk = kwargs.get("policy_kwargs")
    if pk is not None:
        if not isinstance(pk, dict):
            raise ValueError(f"policy_kwargs must be a YAML mapping (e.g. {{net_arch: [64, 64]}}), got {pk!r}")
        pk = dict(pk)
        if "net_arch" in pk:
            check_net_arch(pk["net_arch"])
        act = pk.get("activation_fn")
        if isinstance(act, str):
            name = _ACTIVATIONS.get(act.lower())
            if name is None:
                raise ValueError(f"policy_kwargs.activation_fn {act!r} is unknown; allowed: {', '.join(_ACTIVATIONS)}")
            from torch import nn

            pk["activation_fn"] = getattr(nn, name)
        kwargs["policy_kwargs"] = pk
    return special, kwargs


def parse_override(text: str) -> tuple[str, Any]:
    """``"key=value"`` -> ``(key, yaml-parsed value)``; e.g. ``n_steps=64``, ``policy_kwargs={net_arch: [16]}``."""
    if "=" not in text:
        raise ValueError(f"hyperparameter override {text!r} must look like key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ValueError(f"hyperparameter override {text!r} has an empty key")
    try:
        return key, yaml.safe_load(raw)  # safe: a !!python/... tag is a ConstructorError, never run
    except (yaml.YAMLError, RecursionError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(
            f"{key}: the value {raw[:80]!r} is not plain YAML ({first}); allowed: numbers, strings, lists, mappings"
        ) from None


def ALGORITHMS() -> dict[str, type]:
    """``{"ppo": PPO, "sac": SAC, "td3": TD3}``: the stable-baselines3 classes the hyperparameters
    configure (imports stable-baselines3)."""
    from stable_baselines3 import PPO, SAC, TD3

    return {"ppo": PPO, "sac": SAC, "td3": TD3}


def check_keys(algo: str, hp: dict[str, Any]) -> None:
    """``ValueError`` naming the first key of ``hp`` that is neither a :data:`SPECIAL_KEYS` entry nor a
    keyword of the stable-baselines3 class of ``algo`` (so a typo fails before any run, not after one)."""
    import inspect

    algo = _check_algo(algo)
    cls: Any = ALGORITHMS()[algo]
    params = {p for p in inspect.signature(cls).parameters if not p.startswith("_")} - {"env", "kwargs"}
    allowed = set(SPECIAL_KEYS) | params
    for key in hp:
        if key not in allowed:
            raise ValueError(f"{algo} has no hyperparameter {key!r}; allowed: {', '.join(sorted(allowed))}")


def check_net_arch(net_arch: Any) -> None:
    """``ValueError`` unless ``net_arch`` (``policy_kwargs.net_arch``: a list of layer widths, or a
    mapping of such lists, e.g. ``{pi: [64], vf: [64]}``) has integer widths >= 1 and at most
    :data:`MAX_POLICY_WEIGHTS` weights between its hidden layers (``[1e6, 1e6]`` asked for 4 TB)."""
    lists = list(net_arch.values()) if isinstance(net_arch, dict) else [net_arch]
    allowed = f"lists of integer layer widths >= 1 with at most {MAX_POLICY_WEIGHTS} weights (MAX_POLICY_WEIGHTS)"
    weights = 0
    for widths in lists:
        if not isinstance(widths, (list, tuple)):
            raise ValueError(f"policy_kwargs.net_arch: got {widths!r}; allowed: {allowed}")
        for w in widths:
            if isinstance(w, bool) or not isinstance(w, int) or w < 1:
                raise ValueError(
                    f"policy_kwargs.net_arch: layer width {w!r} is not an integer >= 1; allowed: {allowed}"
                )
        weights += sum(a * b for a, b in zip(widths, widths[1:], strict=False)) + sum(widths) * MAX_IO_WIDTH
    if weights > MAX_POLICY_WEIGHTS:
        raise ValueError(f"policy_kwargs.net_arch: {net_arch!r} has about {weights:.3g} weights; allowed: {allowed}")


def _schedule(key: str, value: str):
    if not value.startswith("lin_"):
        raise ValueError(f"{key} {value!r}: a string value must be a schedule 'lin_<float>'")
    try:
        start = float(value[4:])
    except ValueError:
        raise ValueError(f"{key} {value!r}: expected 'lin_<float>', e.g. lin_3e-4") from None

    def linear(progress_remaining: float) -> float:  # SB3 passes 1 -> 0 over training
        return progress_remaining * start

    linear.__doc__ = f"linear schedule from {start} to 0"
    return linear


def _check_algo(algo: str) -> str:
    if not isinstance(algo, str) or algo.lower() not in ALGOS:
        raise ValueError(f"unknown RL algorithm {algo!r}; allowed: {', '.join(ALGOS)}")
    return algo.lower()
