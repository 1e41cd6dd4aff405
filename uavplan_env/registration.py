"""The env families, defined once, and their registration with Gymnasium and PettingZoo.

A *family* is one planning task seen two ways: a one-shot member (one step = one whole path =
one cost evaluation) and a sequential member (one step per waypoint).

================  ==================================  ============================  ============
family            one-shot                            sequential                    API
================  ==================================  ============================  ============
``single``        ``uavplan/UAVPathOneShot-v0``       ``uavplan/UAVPath-v0``        Gymnasium
``fleet``         ``uavplan/MultiUAVPathOneShot-v0``  ``uavplan/MultiUAVPath-v0``   PettingZoo
``mo-single``     ``uavplan/MOUAVPathOneShot-v0``     ``uavplan/MOUAVPath-v0``      MO-Gymnasium
================  ==================================  ============================  ============

MO-Gymnasium (``mo_gymnasium.make(id)``, which is ``gym.make`` without the checker): the
``mo-single`` ids, the single-UAV envs with a vector reward and ``reward_space``
(:mod:`uavplan_env.envs.multi_objective`); Gymnasium ids like the single ones, registered without
a native vector entry point. Nothing imports mo_gymnasium.

Gymnasium (``gym.make`` / ``gym.make_vec``): the single-UAV ids, entry points
:class:`uavplan_env.envs.single_uav.UAVPathEnv` and
:class:`uavplan_env.envs.one_shot.UAVPathOneShotEnv`, native vector envs in
:mod:`uavplan_env.envs.vector`. ``gym.make("uavplan_env:uavplan/UAVPath-v0")`` imports this
package first (the form for remote workers, e.g. RLlib env runners, that did not import it).

PettingZoo (``pettingzoo.make("parallel" | "aec", id)``, when the installed PettingZoo has a
registry): the fleet ids, entry points in :mod:`uavplan_env.multi_uav_v0`. They are *not*
Gymnasium envs: Gymnasium's registry holds them only as pointers, so ``gym.make`` of a fleet id
raises one :class:`~uavplan_env.errors.EnvConfigError` saying how to build it
(:func:`pettingzoo_only`) instead of "Did you mean: UAVPath?". :func:`make` builds any id.

Entry points are strings, so importing ``uavplan_env`` imports no env module; and PettingZoo is
not imported either: when it is not loaded yet, the fleet ids are registered by a one-shot import
hook right after ``import pettingzoo`` completes (:func:`register_envs`).
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import gymnasium

__all__ = [
    "FAMILIES",
    "FLEET",
    "MO_SINGLE",
    "SINGLE",
    "Family",
    "family_of",
    "make",
    "pettingzoo_only",
    "register_envs",
]


@dataclass(frozen=True)
class Family:
    """The two env ids of one planning task; ``fleet`` families are PettingZoo ``ParallelEnv`` ids."""

    name: str
    oneshot: str
    sequential: str
    fleet: bool = False
    vector_reward: bool = False

    @property
    def ids(self) -> tuple[str, str]:
        return self.oneshot, self.sequential

    def id(self, kind: str) -> str:
        """The id of member ``kind``: ``"oneshot"`` or ``"sequential"``."""
        if kind not in ("oneshot", "sequential"):
            raise ValueError(f"kind must be 'oneshot' or 'sequential', got {kind!r}")
        return self.oneshot if kind == "oneshot" else self.sequential


SINGLE = Family("single", "uavplan/UAVPathOneShot-v0", "uavplan/UAVPath-v0")
FLEET = Family("fleet", "uavplan/MultiUAVPathOneShot-v0", "uavplan/MultiUAVPath-v0", fleet=True)
MO_SINGLE = Family("mo-single", "uavplan/MOUAVPathOneShot-v0", "uavplan/MOUAVPath-v0", vector_reward=True)
FAMILIES = (SINGLE, FLEET, MO_SINGLE)

_GYM_ENTRY_POINTS: dict[str, tuple[str, str | None]] = {
    SINGLE.sequential: ("uavplan_env.envs.single_uav:UAVPathEnv", "uavplan_env.envs.vector:UAVPathVectorEnv"),
    SINGLE.oneshot: ("uavplan_env.envs.one_shot:UAVPathOneShotEnv", "uavplan_env.envs.vector:UAVPathOneShotVectorEnv"),
    MO_SINGLE.sequential: ("uavplan_env.envs.multi_objective:MOUAVPathEnv", None),
    MO_SINGLE.oneshot: ("uavplan_env.envs.multi_objective:MOUAVPathOneShotEnv", None),
}
_PETTINGZOO_KWARGS = {FLEET.sequential: {}, FLEET.oneshot: {"one_shot": True}}


def family_of(env_id: str) -> Family:
    """The family an env id belongs to; ``ValueError`` listing the known ids otherwise."""
    for fam in FAMILIES:
        if env_id in fam.ids:
            return fam
    known = [i for f in FAMILIES for i in f.ids]
    raise ValueError(f"env id {env_id!r} is not a uavplan planning env; known: {', '.join(known)}")


def make(env_id: str, **kwargs: Any) -> Any:
    """Build any of our ids: a ``gym.Env`` (``gym.make``) or, for a fleet id, the PettingZoo
    ``ParallelEnv`` (``multi_uav_v0.parallel_env``). ``kwargs``: the env's arguments.

    Typed ``Any`` on purpose: which of the two kinds comes back is decided by the runtime id, and
    callers read attributes of our envs (``.unwrapped.scenario``, ``.possible_agents``) that neither
    ``gymnasium.Env`` nor ``ParallelEnv`` declares."""
    fam = family_of(env_id)
    if not fam.fleet:
        return gymnasium.make(env_id, **kwargs)
    from uavplan_env import multi_uav_v0

    return multi_uav_v0.parallel_env(**{**kwargs, **_PETTINGZOO_KWARGS[env_id]})


def pettingzoo_only(**kwargs: Any) -> Any:
    """Gymnasium's entry point of a fleet id: it is a PettingZoo env, so ``gym.make`` ends here in
    one error saying how to build it (``uavplan_env.make`` or ``multi_uav_v0.parallel_env``)."""
    from uavplan_env.errors import EnvConfigError

    raise EnvConfigError(
        "the fleet ids (" + ", ".join(FLEET.ids) + ") are PettingZoo envs, not Gymnasium ones: build them with "
        "uavplan_env.multi_uav_v0.parallel_env() (one_shot=True for the one-shot id), "
        "pettingzoo's parallel registry, or uavplan_env.make(env_id); gym.make builds "
        + ", ".join(SINGLE.ids + MO_SINGLE.ids)
    )


def register_envs() -> None:
    """Register every id above that is not registered yet (so a second call changes nothing).

    The Gymnasium ids are registered at once. The PettingZoo ids need PettingZoo's registry: if
    ``pettingzoo`` is already imported they are registered now, otherwise right after it is first
    imported (so ``import uavplan_env`` does not pay for PettingZoo's import)."""
    for env_id, (entry_point, vector_entry_point) in _GYM_ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, vector_entry_point=vector_entry_point)
    for env_id in FLEET.ids:  # pointers only: gym.make of them says how to build the PettingZoo env
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point="uavplan_env.registration:pettingzoo_only")
    if "pettingzoo" in sys.modules:
        _register_pettingzoo(sys.modules["pettingzoo"])
    elif not any(isinstance(f, _PettingZooHook) for f in sys.meta_path):
        sys.meta_path.insert(0, _PettingZooHook())


def _register_pettingzoo(pettingzoo: ModuleType) -> None:
    if not hasattr(pettingzoo, "register"):  # PettingZoo < 1.27 has no registry
        return
    for env_id, kwargs in _PETTINGZOO_KWARGS.items():
        for kind, registry, entry in (
            ("parallel", pettingzoo.parallel_registry, "uavplan_env.multi_uav_v0:parallel_env"),
            ("aec", pettingzoo.aec_registry, "uavplan_env.multi_uav_v0:env"),
        ):
            if env_id not in registry:
                pettingzoo.register(kind, env_id, entry_point=entry, kwargs=dict(kwargs))


class _PettingZooHook(importlib.abc.MetaPathFinder):
    """Finds ``pettingzoo`` through the normal finders and, once its module has executed, registers
    the fleet ids in its registry and removes itself from ``sys.meta_path``. It stays until then: a
    spec that is only looked up (``importlib.util.find_spec("pettingzoo")``, an "is it installed"
    check) is never executed, and the import after it must still register."""

    def find_spec(self, fullname: str, path: Any, target: ModuleType | None = None) -> Any:
        if fullname != "pettingzoo":
            return None
        spec = importlib.machinery.PathFinder.find_spec(fullname, path)
        if spec is None or spec.loader is None:
            return spec
        loader = spec.loader
        exec_module = loader.exec_module

        def exec_and_register(module: ModuleType) -> None:
            exec_module(module)
            if self in sys.meta_path:
                sys.meta_path.remove(self)
            _register_pettingzoo(module)

        loader.exec_module = exec_and_register  # type: ignore[method-assign]
        return spec
