"""RL baselines: rl-zoo3-style YAML, SB3 training smoke runs, saved models that evaluate re-scores, CLI."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import yaml

import uavplan_env as ue  # noqa: F401  (registers the ids)
from baselines.cli import main
from baselines.rl import zoo
from baselines.rl.evaluate import evaluate_folder
from baselines.rl.train import ALGORITHMS, make_env, make_model, read_monitor, train

TINY = {"policy_kwargs": {"net_arch": [8]}}
PPO_TINY = {**TINY, "n_steps": 64, "batch_size": 64, "n_epochs": 2}
OFF_TINY = {**TINY, "learning_starts": 100, "batch_size": 32, "buffer_size": 5000}


# ----------------------------------------------------------------------------- hyperparameters
def _entries():
    for algo in zoo.ALGOS:
        with open(zoo.hyperparams_path(algo), encoding="utf-8") as fh:
            for env_id in yaml.safe_load(fh):
                yield algo, env_id


@pytest.mark.parametrize(("algo", "env_id"), list(_entries()))
def test_every_yaml_entry_builds_its_model_with_gamma_one(algo, env_id):
    hp = zoo.load_hyperparams(algo, env_id, {"n_envs": 1})
    assert hp["gamma"] == 1.0  # the undiscounted return is -cost: any other gamma would optimise something else
    venv = make_env(env_id, 1, seed=0, normalize=hp.get("normalize", False), gamma=hp["gamma"])
    model = make_model(algo, venv, hp, seed=0, fleet=env_id.startswith("uavplan/Multi"))
    assert isinstance(model, ALGORITHMS()[algo])  # unknown keys or bad values would have raised
    venv.close()


def test_load_merge_and_split(tmp_path):
    hp = zoo.load_hyperparams("ppo", "uavplan/UAVPath-v0", {"policy_kwargs": {"net_arch": [7]}, "n_steps": 8})
    assert hp["n_steps"] == 8 and hp["policy_kwargs"] == {"net_arch": [7]}
    special, kwargs = zoo.split_hyperparams(
        {**hp, "learning_rate": "lin_2e-3", "policy_kwargs": {"activation_fn": "tanh"}}
    )
    assert set(special) == {"n_timesteps", "n_envs", "policy", "normalize"}
    assert kwargs["learning_rate"](0.25) == pytest.approx(5e-4)  # SB3 passes progress_remaining 1 -> 0
    from torch import nn

    assert kwargs["policy_kwargs"]["activation_fn"] is nn.Tanh
    with pytest.raises(KeyError, match="entries: uavplan/"):
        zoo.load_hyperparams("sac", "CartPole-v1")
    with pytest.raises(ValueError, match="allowed: ppo, sac, td3"):
        zoo.load_hyperparams("dqn", "uavplan/UAVPath-v0")
    with pytest.raises(ValueError, match="activation_fn 'swish' is unknown"):
        zoo.split_hyperparams({"policy_kwargs": {"activation_fn": "swish"}})
    with pytest.raises(ValueError, match="lin_<float>"):
        zoo.split_hyperparams({"learning_rate": "fast"})
    assert zoo.parse_override("policy_kwargs={net_arch: [16]}") == ("policy_kwargs", {"net_arch": [16]})
    with pytest.raises(ValueError, match="key=value"):
        zoo.parse_override("n_steps")


# ----------------------------------------------------------------------------- training
def _check_folder(out, episodes=3):
    for name in ("model.zip", "run.json", "progress.csv", "learning_curve.png"):
        assert (out / name).exists(), name
    assert list(out.glob("events.out.tfevents.*")), "no TensorBoard file"
    _, returns = read_monitor(out / "monitor")
    assert len(returns) > 0 and np.all(returns < 0)
    eps, info = evaluate_folder(out, episodes=episodes, seed=123)
    for e in eps:  # the flown path, re-scored with a fresh PathCost, costs exactly -return
        assert np.isfinite(e.cost) and abs(e.gap) <= 1e-9 * e.cost
    return eps, info


@pytest.mark.parametrize(
    ("algo", "env_id", "steps", "hp"),
    [
        ("ppo", "uavplan/UAVPathOneShot-v0", 2048, PPO_TINY),
        ("ppo", "uavplan/UAVPath-v0", 2048, PPO_TINY),
        ("sac", "uavplan/UAVPath-v0", 2000, OFF_TINY),
        ("td3", "uavplan/UAVPathOneShot-v0", 2000, OFF_TINY),
    ],
)
def test_smoke_train_save_evaluate(tmp_path, algo, env_id, steps, hp):
    res = train(
        algo,
        env_id,
        timesteps=steps,
        seed=0,
        out=tmp_path,
        hyperparams=hp,
        progress=False,
        log_formats=("csv", "tensorboard"),
    )
    assert res.timesteps >= steps
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["algo"] == algo and run["env_id"] == env_id and run["hyperparams"]["gamma"] == 1.0
    eps, _ = _check_folder(tmp_path)
    assert [e.length for e in eps] == [1 if "OneShot" in env_id else 10] * 3


def test_fleet_shared_policy_ppo_trains_and_evaluates(tmp_path):
    res = train(
        "ppo",
        "uavplan/MultiUAVPath-v0",
        timesteps=960,
        seed=0,
        out=tmp_path,
        hyperparams={**PPO_TINY, "n_steps": 40, "batch_size": 60},
        progress=False,
        log_formats=("csv",),
    )
    assert res.timesteps == 960  # agent-steps: 2 fleets x 3 UAVs x 160 parallel steps
    steps, returns = read_monitor(tmp_path / "monitor")
    assert len(returns) == 2 * 16 and steps[-1] == 2 * 16 * 10  # fleet episodes, from FleetMonitor
    eps, _ = evaluate_folder(tmp_path, episodes=2, seed=5)
    assert all(len(e.waypoints) == 3 and abs(e.gap) <= 1e-9 * e.cost for e in eps)


def read_monitor_file(path):
    with open(path, encoding="utf-8") as fh:
        fh.readline()  # the JSON header line
        return np.array([float(r["r"]) for r in csv.DictReader(fh)])


def test_training_is_deterministic_on_cpu(tmp_path):
    def params(seed, sub):
        res = train(
            "ppo",
            "uavplan/UAVPathOneShot-v0",
            timesteps=256,
            seed=seed,
            out=tmp_path / sub,
            hyperparams=PPO_TINY,
            progress=False,
            log_formats=("csv",),
        )
        flat = np.concatenate([p.detach().numpy().ravel() for p in res.model.policy.parameters()])
        per_copy = [read_monitor_file(f) for f in sorted((tmp_path / sub / "monitor").glob("*.csv"))]
        return flat, np.concatenate(per_copy)  # per copy: the wall-clock interleaving of copies may differ

    a, ra = params(4, "a")
    b, rb = params(4, "b")
    c, _ = params(5, "c")
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ra, rb)
    assert not np.array_equal(a, c)


# ----------------------------------------------------------------------------- CLI
def test_cli_train_then_evaluate(tmp_path, capsys):
    out = tmp_path / "ppo"
    assert (
        main(
            [
                "train",
                "--algo",
                "ppo",
                "--env",
                "uavplan/UAVPathOneShot-v0",
                "--timesteps",
                "128",
                "--seed",
                "1",
                "--out",
                str(out),
                "--no-progress",
                "--hyperparams",
                "n_steps=32",
                "batch_size=32",
                "policy_kwargs={net_arch: [8]}",
            ]
        )
        == 0
    )
    assert "trained ppo on uavplan/UAVPathOneShot-v0" in capsys.readouterr().out
    assert main(["evaluate", "--model", str(out), "--episodes", "3", "--seed", "50"]) == 0
    text = capsys.readouterr().out
    assert "mean return" in text and "seeds 50..52" in text
    with open(out / "eval" / "episodes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3
    for r in rows:
        assert float(r["return"]) == pytest.approx(-float(r["cost"]), rel=1e-9)


def test_cli_bad_arguments(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["train", "--algo", "dqn", "--out", str(tmp_path)])
    assert exc.value.code == 2 and "invalid choice: 'dqn'" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="has no entry for env id 'CartPole-v1'"):
        main(["train", "--algo", "sac", "--env", "CartPole-v1", "--out", str(tmp_path)])
    with pytest.raises(SystemExit, match="--hyperparams: .*key=value"):
        main(["train", "--algo", "ppo", "--out", str(tmp_path), "--hyperparams", "n_steps"])
    with pytest.raises(SystemExit, match="run.json not found"):
        main(["evaluate", "--model", str(tmp_path / "nowhere")])
    with pytest.raises(SystemExit) as exc:
        main(["train", "--algo", "ppo", "--out", str(tmp_path), "--timesteps", "0"])
    assert exc.value.code == 2


@pytest.mark.slow
def test_ppo_learns_on_the_one_shot_env(tmp_path):
    """20k one-shot episodes: the last 10% of the episodes cost less than the first 10% (median)."""
    train(
        "ppo", "uavplan/UAVPathOneShot-v0", timesteps=20_000, seed=0, out=tmp_path, progress=False, log_formats=("csv",)
    )
    _, returns = read_monitor(tmp_path / "monitor")
    k = len(returns) // 10
    assert np.median(-returns[-k:]) < 0.8 * np.median(-returns[:k])


# ----------------------------------------------------------------------------- trust: no code runs from a model folder
class _Payload:
    """Unpickling this runs ``open(marker, "w")``: the marker file is the evidence that code ran."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (exec, (f"open({self.marker!r}, 'w').close()",))


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("ppo_norm")
    train(
        "ppo",
        "uavplan/UAVPathOneShot-v0",
        timesteps=128,
        seed=0,
        out=out,
        hyperparams={**PPO_TINY, "n_steps": 32, "batch_size": 32, "normalize": True},
        progress=False,
        log_formats=("csv",),
    )
    return out


def _copy(src, dst):
    import shutil

    shutil.copytree(src, dst)
    return dst


def _rewrite_data(model_zip, edit):
    import zipfile

    with zipfile.ZipFile(model_zip) as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    edit(data)
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(model_zip, "w") as z:
        for n, b in members.items():
            z.writestr(n, b)


def _serialized(obj):
    import base64

    import cloudpickle

    return {":type:": "<class 'x'>", ":serialized:": base64.b64encode(cloudpickle.dumps(obj)).decode()}


def test_own_model_loads_safely_and_flies_as_sb3_load_does(trained):
    assert (trained / "vecnormalize.npz").exists() and not (trained / "vecnormalize.pkl").exists()
    safe, _ = evaluate_folder(trained, episodes=3, seed=7)
    trusted, _ = evaluate_folder(trained, episodes=3, seed=7, trust_model=True)  # SB3's own ALGO.load
    assert [e.cost for e in safe] == [e.cost for e in trusted]
    assert all(np.isfinite(e.cost) and abs(e.gap) <= 1e-9 * e.cost for e in safe)


def test_safe_normalizer_equals_vecnormalize(trained):
    from stable_baselines3.common.vec_env import VecNormalize

    from baselines.rl.safeload import load_normalizer
    from baselines.rl.vec import save_normalizer

    venv = make_env("uavplan/UAVPathOneShot-v0", 1, seed=0)
    vn = VecNormalize(venv, gamma=1.0)
    rng = np.random.default_rng(0)
    vn.obs_rms.mean = rng.normal(size=vn.obs_rms.mean.shape)
    vn.obs_rms.var = rng.uniform(0.1, 3, size=vn.obs_rms.var.shape)
    folder = trained.parent / "norm_check"
    folder.mkdir()
    save_normalizer(vn, folder / "vecnormalize.npz")
    norm = load_normalizer(folder)
    obs = rng.normal(scale=5, size=(4, *vn.obs_rms.mean.shape))  # some beyond clip_obs
    np.testing.assert_array_equal(norm(obs), vn.normalize_obs(obs))
    venv.close()


def test_pickle_payload_in_vecnormalize_runs_no_code(trained, tmp_path):
    import pickle

    from baselines.rl.safeload import ModelTrustError

    folder = _copy(trained, tmp_path / "m")
    (folder / "vecnormalize.npz").unlink()
    marker = tmp_path / "ran"
    (folder / "vecnormalize.pkl").write_bytes(pickle.dumps(_Payload(marker)))
    refusal = r"vecnormalize.pkl: a pickle; refused: reading it can run code.*--trust-model"
    with pytest.raises(ModelTrustError, match=refusal):
        evaluate_folder(folder, episodes=1)
    assert not marker.exists()
    with pytest.raises(SystemExit, match="--trust-model") as exc:
        main(["evaluate", "--model", str(folder), "--episodes", "1"])
    assert exc.value.code == 2 and not marker.exists()
    with pytest.raises(ValueError, match="not a VecNormalize pickle"):  # trusted: the payload is real, and it runs
        evaluate_folder(folder, episodes=1, trust_model=True)
    assert marker.exists()


def test_cloudpickled_entry_in_model_zip_runs_no_code(trained, tmp_path):
    from baselines.rl.safeload import ModelTrustError

    marker = tmp_path / "ran"
    foreign = _copy(trained, tmp_path / "foreign")
    _rewrite_data(foreign / "model.zip", lambda d: d.update(evil=_serialized(_Payload(marker))))
    refusal = r"data entries evil are cloudpickled.*refused: unpickling.*--trust-model"
    with pytest.raises(ModelTrustError, match=refusal):
        evaluate_folder(foreign, episodes=1)
    assert not marker.exists()
    # in an entry SB3 itself pickles: never decoded, the model is rebuilt from run.json and flies
    space = _copy(trained, tmp_path / "space")
    _rewrite_data(space / "model.zip", lambda d: d["observation_space"].update(_serialized(_Payload(marker))))
    eps, _ = evaluate_folder(space, episodes=1)
    assert np.isfinite(eps[0].cost) and not marker.exists()
    with pytest.raises(ValueError):  # SB3's own load unpickles it: the payload runs
        evaluate_folder(space, episodes=1, trust_model=True)
    assert marker.exists()


def test_bad_model_folders_are_one_clear_error(trained, tmp_path):
    wrong = _copy(trained, tmp_path / "sac_on_ppo")
    run = json.loads((wrong / "run.json").read_text())
    sac = {**run, "algo": "sac", "hyperparams": {"policy_kwargs": {"net_arch": [8]}}}
    (wrong / "run.json").write_text(json.dumps(sac))
    with pytest.raises(ValueError, match="policy weights do not fit the sac policy"):
        evaluate_folder(wrong, episodes=1)
    with pytest.raises(ValueError, match="cannot be loaded as sac"):
        evaluate_folder(wrong, episodes=1, trust_model=True)
    listed = _copy(trained, tmp_path / "listed")
    (listed / "run.json").write_text("[1, 2]")
    with pytest.raises(SystemExit, match="run.json: must be a JSON object") as exc:
        main(["evaluate", "--model", str(listed)])
    assert exc.value.code == 2
    garbage = _copy(trained, tmp_path / "garbage")
    (garbage / "vecnormalize.npz").unlink()
    (garbage / "vecnormalize.pkl").write_bytes(b"\x80\x04garbage")
    with pytest.raises(SystemExit, match="not a VecNormalize pickle"):
        main(["evaluate", "--model", str(garbage), "--trust-model"])
    (garbage / "vecnormalize.pkl").unlink()
    (garbage / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(SystemExit, match="not a stable-baselines3 model.zip"):
        main(["evaluate", "--model", str(garbage)])
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--model", str(trained), "--device", "bogus"])
    assert exc.value.code == 2


def test_sb3_logs_to_stdout_only_when_verbose() -> None:
    """SAC dumps its logger every 4 episodes: with the stdout format at verbose 0 a 2,000-step run
    printed 500 tables. At verbose 0 only the CSV/TensorBoard logs get them."""
    from baselines.rl.train import logger_formats

    assert logger_formats(("stdout", "csv", "tensorboard"), 0) == ["csv", "tensorboard"]
    assert logger_formats(("stdout", "csv"), 1) == ["stdout", "csv"]


@pytest.mark.slow
def test_sac_at_verbose_0_prints_no_log_tables(tmp_path, capfd):
    train("sac", "uavplan/UAVPath-v0", timesteps=120, seed=0, out=tmp_path, hyperparams=OFF_TINY, progress=False)
    assert "|" not in capfd.readouterr().out
    assert (tmp_path / "progress.csv").read_text().count("\n") >= 2  # the tables went to the CSV


@pytest.mark.parametrize(
    "y",
    [
        np.linspace(-150.0, -300.0, 50),  # feasible paths only: within a decade
        np.concatenate([np.full(20, -20000.0), np.linspace(-400.0, -150.0, 30)]),  # penalised, then feasible
    ],
    ids=["one decade", "four decades"],
)
def test_the_learning_curve_axis_has_readable_tick_labels(y):
    """learning_curve.png's return axis: at least four labelled ticks inside the plotted range, as
    plain numbers (matplotlib's symlog default labelled one tick per decade, often just one)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from baselines.rl.train import set_return_axis

    fig, ax = plt.subplots()
    ax.plot(np.arange(len(y)), y, ".")
    set_return_axis(ax, y)
    fig.canvas.draw()
    lo, hi = ax.get_ylim()
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text() and lo <= t.get_position()[1] <= hi]
    plt.close(fig)
    assert len(labels) >= 4 and not any("^" in t or "10" == t[-2:] and "$" in t for t in labels), labels


@pytest.mark.parametrize("algo", ["mappo", "ippo", "rllib-ppo"])
def test_evaluate_says_what_a_multi_agent_run_folder_holds(tmp_path, algo, capsys):
    """``uavplan train`` saves these too, but ``evaluate`` flies the SB3 models: one line says so and
    where the run's own evaluation is (it answered "algo must be one of ppo, sac, td3")."""
    from baselines.cli import main

    (tmp_path / "run.json").write_text(json.dumps({"algo": algo, "env_id": "uavplan/MultiUAVPath-v0"}))
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--model", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and len(err.splitlines()) == 1
    assert f"a {algo} run" in err and "flies the stable-baselines3 models (ppo, sac, td3) only" in err
    assert ("policy_cost" if algo != "rllib-ppo" else "progress.csv") in err
    with pytest.raises(SystemExit):
        main(["evaluate", "--help"])
    assert "mappo, ippo and rllib-ppo runs are not flown here" in " ".join(capsys.readouterr().out.split())
