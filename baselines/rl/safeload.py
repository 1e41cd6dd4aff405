"""Load a ``uavplan train`` folder without running code from it (unless the user trusts the folder).

A pickle (``pickle.load``, ``cloudpickle.loads``) can run any code while it loads, so a model
folder from somewhere else must not be unpickled by default. Safe by default:

* ``run.json`` is plain JSON (algo, env id, env kwargs, hyperparameters);
* ``vecnormalize.npz`` holds the normalisation statistics as arrays (``np.load(allow_pickle=False)``);
* ``model.zip``: only ``policy.pth`` (``torch.load(weights_only=True)``, tensors only) and the
  JSON-readable entries of its ``data`` member are read. The model is rebuilt from ``run.json``
  exactly as training built it (:func:`baselines.rl.train.make_model`) and the weights are
  loaded into it. The entries stable-baselines3 writes as cloudpickle (the spaces, the policy
  class, schedules: those ``data`` entries that carry a ``":serialized:"`` key) are never decoded;
  the rebuilt model has its own. A pickled entry SB3 itself does not write is refused.

``trust_model=True`` (``uavplan evaluate --trust-model``) restores the old behaviour: ``ALGO.load`` (which
unpickles the ``data`` entries) and ``vecnormalize.pkl`` through ``pickle``. Use it only for a
folder you made yourself or trust as you would trust running its author's code.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from baselines.errors import ModelTrustError
from baselines.rl.vec import NORMALIZER_NPZ

__all__ = [
    "TRUST_HINT",
    "ModelTrustError",
    "check_env_id",
    "load_normalizer",
    "load_trained",
    "read_run_json",
    "zip_data",
]

#: how the user says "run code from this folder"
TRUST_HINT = (
    "pass --trust-model (Python: trust_model=True) only if you trust this folder as you would trust running its code"
)
#: the ``data`` entries stable-baselines3 (2.x) itself may write as cloudpickle; never decoded without trust
SB3_PICKLED = frozenset(
    {
        "policy_class",
        "observation_space",
        "action_space",
        "lr_schedule",
        "learning_rate",
        "clip_range",
        "clip_range_vf",
        "policy_kwargs",
        "_last_obs",
        "_last_episode_starts",
        "_last_original_obs",
        "ep_info_buffer",
        "ep_success_buffer",
        "action_noise",
        "replay_buffer_class",
        "replay_buffer_kwargs",
        "target_kl",
        "use_sde",
        "sde_sample_freq",
        "train_freq",
        "target_entropy",
        "ent_coef",
        "rollout_buffer_class",
        "rollout_buffer_kwargs",
        "normalize_advantage",
        "_vec_normalize_env",
        "_logger",
        "_custom_logger",
    }
)
#: caps on what is read from a model folder (bytes)
MAX_JSON_BYTES = 1 << 20
MAX_DATA_BYTES = 16 << 20
MAX_WEIGHTS_BYTES = 1 << 30
NORMALIZER_PKL = "vecnormalize.pkl"


def _read_capped(path: Path, cap: int, what: str) -> bytes:
    import os
    import stat

    try:
        st = os.stat(path)
    except OSError as exc:
        raise FileNotFoundError(
            f"{path} not found ({exc.strerror}): pass the --out folder of a `uavplan train` run"
        ) from None
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{path}: {what} must be a regular file")
    if st.st_size > cap:
        raise ValueError(f"{path}: {what} is {st.st_size} bytes; the limit is {cap} bytes")
    return path.read_bytes()


#: algorithms ``uavplan train`` saves that ``uavplan evaluate`` does not fly, and what to read instead
NOT_EVALUATED: dict[str, str] = {
    algo: f"a {algo} run ({lib}): uavplan evaluate flies the stable-baselines3 models (ppo, sac, td3) only; {instead}"
    for algo, lib, instead in (
        (
            "mappo",
            "BenchMARL",
            "its greedy fleet flight is already re-scored in run.json (policy_cost, policy_feasible) "
            "and policy_waypoints.npy",
        ),
        (
            "ippo",
            "BenchMARL",
            "its greedy fleet flight is already re-scored in run.json (policy_cost, policy_feasible) "
            "and policy_waypoints.npy",
        ),
        ("rllib-ppo", "RLlib", "its learning curve is in progress.csv and run.json (episode_return_mean)"),
    )
}


def read_run_json(folder: str | Path) -> dict[str, Any]:
    """``run.json`` of a train folder, checked: a JSON object with ``algo`` (ppo/sac/td3) and ``env_id`` strings."""
    from baselines.rl.zoo import ALGOS

    path = Path(folder) / "run.json"
    try:
        info = json.loads(_read_capped(path, MAX_JSON_BYTES, "run.json").decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{path}: not a JSON file ({type(exc).__name__})") from None
    if not isinstance(info, dict):
        what = type(info).__name__
        raise ValueError(f"{path}: must be a JSON object (algo, env_id, ...), got a {what}")  # noqa: TRY004
    if info.get("algo") in NOT_EVALUATED:
        raise ValueError(f"{path}: {NOT_EVALUATED[info['algo']]}")
    if info.get("algo") not in ALGOS:
        raise ValueError(f"{path}: algo must be one of {', '.join(ALGOS)}, got {info.get('algo')!r}")
    if not isinstance(info.get("env_id"), str):
        raise ValueError(f"{path}: env_id must be a string, got {info.get('env_id')!r}")  # noqa: TRY004
    for key in ("env_kwargs", "hyperparams"):
        if not isinstance(info.get(key, {}), dict):
            raise ValueError(f"{path}: {key} must be a JSON object, got {type(info[key]).__name__}")  # noqa: TRY004
    return info


def check_env_id(env_id: str, path: Path, trust: bool) -> None:
    """Refuse a ``run.json`` ``env_id`` that would import a module: Gymnasium imports the module named
    before a colon (``"mod:uavplan/UAVPath-v0"`` runs ``mod.py`` from the current directory, e.g. one
    shipped in the folder). Without trust only the uavplan ids, bare or after ``uavplan_env:``."""
    from uavplan_env.registration import FAMILIES

    ids = [i for fam in FAMILIES for i in fam.ids]
    if trust or env_id in ids or (env_id.startswith("uavplan_env:") and env_id.split(":", 1)[1] in ids):
        return
    raise ModelTrustError(
        f"{path}: env_id {env_id[:200]!r} is not a uavplan env id; allowed: {', '.join(ids)} (optionally "
        f"prefixed 'uavplan_env:'); refused: a 'module:' prefix would import that module; {TRUST_HINT}"
    )


def zip_data(model_file: str | Path) -> tuple[dict[str, Any], list[str]]:
    """``(plain, pickled)`` of ``model.zip``'s ``data``: JSON entries as read; names of the cloudpickled ones.

    Nothing is decoded from a pickled entry (its ``":serialized:"`` string stays unread).
    """
    path = Path(model_file)
    _read_capped(path, MAX_WEIGHTS_BYTES, "model.zip")  # regular file, bounded
    try:
        with zipfile.ZipFile(path) as archive:
            info = archive.getinfo("data")
            if info.file_size > MAX_DATA_BYTES:
                raise ValueError(f"{path}: its data entry is {info.file_size} bytes; the limit is {MAX_DATA_BYTES}")
            raw = archive.read("data")
    except KeyError:
        raise ValueError(f"{path}: not a stable-baselines3 model (no data entry)") from None
    except (zipfile.BadZipFile, OSError) as exc:
        raise ValueError(f"{path}: not a stable-baselines3 model.zip ({exc})") from None
    try:
        table = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{path}: its data entry is not JSON ({type(exc).__name__})") from None
    if not isinstance(table, dict):
        raise ValueError(f"{path}: its data entry must be a JSON object")  # noqa: TRY004
    plain = {k: v for k, v in table.items() if not (isinstance(v, dict) and ":serialized:" in v)}
    return plain, [k for k in table if k not in plain]


def _weights(model_file: Path, device: str) -> dict[str, Any]:
    import pickle

    import torch

    with zipfile.ZipFile(model_file) as archive:
        if "policy.pth" not in archive.namelist():
            raise ValueError(f"{model_file}: no policy.pth (the policy weights)")
        with archive.open("policy.pth") as fh:
            try:
                return torch.load(fh, map_location=device, weights_only=True)
            except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, OSError) as exc:  # more than tensors
                raise ModelTrustError(
                    f"{model_file}: policy.pth holds more than tensors ({type(exc).__name__}); "
                    f"refused: loading it would unpickle objects; {TRUST_HINT}"
                ) from None


def load_trained(folder: str | Path, device: str = "cpu", trust_model: bool = False) -> tuple[Any, dict[str, Any]]:
    """``(model, run_info)`` from a ``train`` output folder; see the module docstring for what is read.

    Raises ``FileNotFoundError`` (no such file), ``ModelTrustError`` (would need unpickling and
    ``trust_model`` is false) and ``ValueError`` (the folder is not a model this code can fly).
    """
    trust = bool(trust_model)
    from baselines.rl.train import ALGORITHMS, is_fleet_id, make_env, make_model  # train never imports this module

    folder = Path(folder)
    info = read_run_json(folder)
    check_env_id(info["env_id"], folder / "run.json", trust)
    model_file = folder / "model.zip"
    algo = info["algo"]
    if trust:
        _read_capped(model_file, MAX_WEIGHTS_BYTES, "model.zip")
        try:
            cls: Any = ALGORITHMS()[algo]
            return cls.load(model_file, device=device), info
        except (KeyError, ValueError, TypeError, AttributeError, RuntimeError, EOFError, ImportError) as exc:
            raise ValueError(f"{model_file}: cannot be loaded as {algo} ({type(exc).__name__}: {exc})") from None
    plain, pickled = zip_data(model_file)
    foreign = sorted(set(pickled) - SB3_PICKLED)
    if foreign:
        raise ModelTrustError(
            f"{model_file}: data entries {', '.join(foreign)} are cloudpickled and are not "
            f"ones stable-baselines3 writes; refused: unpickling them could run code; {TRUST_HINT}"
        )
    env_id = info["env_id"]
    hp = {k: v for k, v in info.get("hyperparams", {}).items()}
    if algo != "ppo":
        hp["buffer_size"] = 1  # no replay memory is needed to predict
    try:
        venv = make_env(env_id, 1, 0, info.get("env_kwargs", {}))
        model = make_model(algo, venv, hp, 0, device=device, fleet=is_fleet_id(env_id))
    except (KeyError, ValueError, TypeError) as exc:
        why = f"{type(exc).__name__}: {exc}"
        raise ValueError(f"{folder / 'run.json'}: cannot rebuild the {algo} model ({why})") from None
    for space in ("observation_space", "action_space"):
        stored = plain.get(space)
        shape = getattr(getattr(model, space), "shape", None)
        saved = None if not isinstance(stored, dict) else stored.get("_shape")
        if isinstance(saved, list) and shape is not None and tuple(saved) != tuple(shape):
            raise ValueError(
                f"{model_file}: trained with {space} shape {tuple(saved)}, but {env_id} with run.json's "
                f"env_kwargs gives {tuple(shape)}"
            )
    state = _weights(model_file, device)
    try:
        model.policy.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError, AttributeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(
            f"{model_file}: its policy weights do not fit the {algo} policy run.json describes ({first})"
        ) from None
    model.policy.set_training_mode(False)
    return model, info


def load_normalizer(folder: str | Path, trust: bool = False) -> Callable[[Any], Any] | None:
    """The observation transform a model was trained with (``VecNormalize.normalize_obs``), or None.

    Reads ``vecnormalize.npz``; a folder with only the old ``vecnormalize.pkl`` is refused unless
    ``trust`` (then ``pickle.load``).
    """
    folder = Path(folder)
    npz, pkl = folder / NORMALIZER_NPZ, folder / NORMALIZER_PKL
    if npz.exists():
        _read_capped(npz, MAX_WEIGHTS_BYTES, NORMALIZER_NPZ)
        try:
            with np.load(npz, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
            raise ValueError(f"{npz}: not a normalisation file of arrays ({type(exc).__name__}: {exc})") from None
        return _normalizer(npz, arrays)
    if not pkl.exists():
        return None
    if not trust:
        raise ModelTrustError(
            f"{pkl}: a pickle; refused: reading it can run code from the folder "
            f"(new runs write {NORMALIZER_NPZ}); {TRUST_HINT}"
        )
    import pickle

    try:
        with open(pkl, "rb") as fh:
            vn = pickle.load(fh)  # VecNormalize without its venv: normalize_obs needs only obs_rms
        vn.training = False
        vn.norm_reward = False
        return vn.normalize_obs
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError, ValueError, IndexError) as exc:
        raise ValueError(f"{pkl}: not a VecNormalize pickle ({type(exc).__name__})") from None


def _normalizer(path: Path, z: dict[str, np.ndarray]) -> Callable[[Any], Any]:
    try:
        norm_obs, clip, eps = bool(z["norm_obs"]), float(z["clip_obs"]), float(z["epsilon"])
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{path}: needs norm_obs, clip_obs and epsilon scalars") from None
    keys = sorted(k.split(".", 1)[1] for k in z if k.startswith("obs_mean."))
    try:
        if keys:
            stats = {
                k: (z[f"obs_mean.{k}"].astype(np.float64), np.sqrt(z[f"obs_var.{k}"].astype(np.float64) + eps))
                for k in keys
            }
        else:
            mean, scale = z["obs_mean"].astype(np.float64), np.sqrt(z["obs_var"].astype(np.float64) + eps)
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{path}: needs obs_mean and obs_var arrays of numbers") from None

    def normalize_obs(obs: Any) -> Any:
        if not norm_obs:
            return obs
        if keys:
            out = dict(obs)
            for k, (m, s) in stats.items():
                out[k] = np.clip((obs[k] - m) / s, -clip, clip).astype(np.float32)
            return out
        return np.clip((obs - mean) / scale, -clip, clip).astype(np.float32)

    return normalize_obs
