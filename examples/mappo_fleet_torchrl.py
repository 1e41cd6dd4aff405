"""MAPPO on the batched fleet env ``FleetTorchEnv``, in plain TorchRL (CleanRL-short, one file).

    python examples/mappo_fleet_torchrl.py --frames 200000 --num-envs 64 --fleet-size 1,3

Shared actor (each UAV its own observation), centralised critic (all observations), PPO's clipped
loss with GAE, on ``num_envs`` fleets stepped together (one cost call per step). What the docs'
key table does not spell out and a loop on ``FleetTorchEnv`` needs:

* ``done``/``terminated`` sit at the root, shape ``(N, 1)``: GAE and ``ClipPPOLoss`` read them
  next to the agents' rewards ``(N, M, 1)``, so they are expanded to that shape first (``expand_done``).
* rewards are minus the fleet cost, about -1e2 for a feasible fleet and -1e4 or worse for a
  penalised one: divided by ``REWARD_SCALE = 1e4`` for training (returns then lie in about [-10, 0]).
* with ``fleet_size`` the group holds ``("uav", "mask")`` ``(N, M)``: an absent UAV reads zeros,
  gets reward 0 and its action is ignored; its rows are left out of every loss term (``masked_mean``).
* the observation ends with ``3 (M - 1)`` teammate offsets, then (with ``fleet_size`` or
  ``teammate_radius``) ``M - 1`` teammate flags (1 flies / visible), then (``agent_id``) an M-entry
  one-hot id: ``teammate_flags`` slices them (docs/envs.md, "Observation").
* the greedy fleet is re-scored with ``PathCost(scenario)(waypoints, active=mask)``: ``active`` is an
  argument of the cost *call*, not of ``PathCost(...)``; the return is minus that cost.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
from torchrl.objectives import ClipPPOLoss, ValueEstimators

import uavplan_env as ue
from uavplan_env.torchrl import FleetTorchEnv

REWARD_SCALE = 1e4  # fleet costs: ~1e2 feasible, ~1e4+ penalised


def expand_done(td, n_uav):
    """Copy the root ``done``/``terminated`` (N, 1) to ``("uav", ...)`` (N, M, 1), where GAE reads them."""
    for key in ("done", "terminated"):
        flag = td.get(("next", key))
        td.set(("next", "uav", key), flag.unsqueeze(-2).expand(*flag.shape[:-1], n_uav, 1))
    return td


def masked_mean(x, mask):
    """Mean of a per-UAV loss ``x`` (..., M) over the UAVs that fly (``mask`` (..., M)); over all without one."""
    if mask is None:
        return x.mean()
    m = mask.to(x.dtype).reshape(x.shape)
    return (x * m).sum() / m.sum().clamp_min(1.0)


def teammate_flags(obs, n_uav, agent_id=False):
    """The ``M - 1`` teammate flags of observations (..., D) (with ``fleet_size`` or ``teammate_radius``)."""
    end = obs.shape[-1] - (n_uav if agent_id else 0)
    return obs[..., end - (n_uav - 1) : end]


def build(env, hidden):
    n_uav, obs_dim = env.observation_spec["uav", "observation"].shape[-2:]
    act_dim = env.action_spec["uav", "action"].shape[-1]
    actor_net = nn.Sequential(
        MultiAgentMLP(obs_dim, 2 * act_dim, n_uav, centralised=False, share_params=True, depth=2, num_cells=hidden),
        NormalParamExtractor(),
    )
    actor = ProbabilisticActor(
        TensorDictModule(actor_net, in_keys=[("uav", "observation")], out_keys=[("uav", "loc"), ("uav", "scale")]),
        spec=env.action_spec,
        in_keys=[("uav", "loc"), ("uav", "scale")],
        out_keys=[("uav", "action")],
        distribution_class=TanhNormal,
        distribution_kwargs={"low": -1.0, "high": 1.0},
        return_log_prob=True,
    )
    critic = TensorDictModule(  # MAPPO: each UAV's value from every UAV's observation
        MultiAgentMLP(obs_dim, 1, n_uav, centralised=True, share_params=True, depth=2, num_cells=hidden),
        in_keys=[("uav", "observation")],
        out_keys=[("uav", "state_value")],
    )
    return actor, critic


def greedy_fleet(env, actor, seed):
    """Fly every copy once with the mean action; -> (returns (N,), costs (N,)) re-scored with PathCost."""
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    fleet, n = env.fleet, env.fleet.num_envs
    fleet.reset(seed=seed)
    ret = np.zeros(n)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(env.episode_length):
            obs = torch.from_numpy(fleet.state().reshape(n, fleet.n_uav, -1).astype(np.float32))
            td = actor(TensorDict({("uav", "observation"): obs}, batch_size=[n]))
            _, reward, _, _, info = fleet.step_arrays(td.get(("uav", "action")).numpy().astype(np.float64))
            ret += reward.sum(axis=1)
    cost = ue.PathCost(env.scenario)(info["waypoints"], active=info.get("mask"))  # active: a call argument
    return ret, cost.total


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-three")
    ap.add_argument("--frames", type=int, default=200_000, help="env steps of all copies together")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--fleet-size", default="1,3", help="lo,hi UAVs per episode ('' for the whole fleet)")
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--minibatch", type=int, default=256)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--hidden", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (1: fastest for small MLPs)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    size = tuple(int(v) for v in args.fleet_size.split(",")) if args.fleet_size else None
    env = FleetTorchEnv(args.num_envs, scenario=args.scenario, fleet_size=size, seed=args.seed)
    n_uav = env.fleet.n_uav
    actor, critic = build(env, args.hidden)
    loss = ClipPPOLoss(actor, critic, clip_epsilon=0.2, entropy_coeff=1e-3, normalize_advantage=False, reduction="none")
    loss.set_keys(
        reward=("uav", "reward"),
        action=("uav", "action"),
        value=("uav", "state_value"),
        done=("uav", "done"),
        terminated=("uav", "terminated"),
    )
    loss.make_value_estimator(ValueEstimators.GAE, gamma=1.0, lmbda=0.95)
    optim = torch.optim.Adam(loss.parameters(), lr=args.lr)
    per_batch = args.num_envs * env.episode_length  # one episode of every copy per batch
    collector = Collector(env, actor, frames_per_batch=per_batch, total_frames=max(args.frames, per_batch))
    frames = 0
    for it, data in enumerate(collector):
        frames += data.numel()
        data = expand_done(data, n_uav)
        data.set(("next", "uav", "reward"), data.get(("next", "uav", "reward")) / REWARD_SCALE)
        mask = data.get(("uav", "mask"), None)
        episode_return = data.get(("next", "uav", "reward")).sum(dim=(-3, -2, -1)).mean() * REWARD_SCALE
        with torch.no_grad():
            loss.value_estimator(
                data, params=loss.critic_network_params, target_params=loss.target_critic_network_params
            )
        flat = data.reshape(-1)
        for _ in range(args.epochs):
            for idx in torch.randperm(flat.numel()).split(args.minibatch):
                batch = flat[idx]
                out = loss(batch)
                m = batch.get(("uav", "mask"), None)
                total = sum(masked_mean(out[k], m) for k in ("loss_objective", "loss_critic", "loss_entropy"))
                optim.zero_grad()
                total.backward()
                nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
                optim.step()
        flying = "" if mask is None else f", {mask.float().sum(-1).mean():.2f} UAVs flying"
        print(f"iteration {it}: {frames} frames, mean fleet return {episode_return:.1f}{flying}", flush=True)
    collector.shutdown()
    ret, cost = greedy_fleet(env, actor, args.seed + 10_000)
    print(
        f"greedy fleets: median cost {np.median(cost):.1f}; max |return + cost| / cost {np.max(np.abs(ret + cost) / cost):.1e}"
    )
    return ret, cost


if __name__ == "__main__":
    main()
