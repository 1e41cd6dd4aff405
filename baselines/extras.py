"""Which optional extra of ``uavplan`` installs which library, and the one error a command gives
without it.

A core install (``pip install uavplan``, no extras) runs the model, the envs, the optimizers,
``uavplan plan`` and ``uavplan bench functions|single|multi|ablation``; every other command checks
the libraries it needs with :func:`require` before any work and, when one is missing, ends in one
line naming the extra, e.g. ``uavplan train: --algo ppo needs the 'rl' extra (torch is not
installed): pip install 'uavplan[rl]'``. The extras themselves are defined in pyproject.toml.
"""

from __future__ import annotations

import importlib.util

from baselines.errors import MissingExtra

__all__ = ["EXTRA_OF", "MissingExtra", "installed", "missing_message", "require"]

#: import name of an optional library -> the extra of uavplan that installs it
EXTRA_OF: dict[str, str] = {
    "torch": "rl",
    "stable_baselines3": "rl",
    "supersuit": "rl",
    "tensorboard": "rl",
    "torchrl": "marl",
    "tensordict": "marl",
    "benchmarl": "marl",
    "hydra": "marl",
    "ray": "ray",
    "rl_zoo3": "zoo",
    "cma": "cma",
    "nevergrad": "nevergrad",
    "ompl": "ompl",
    "skimage": "ompl",
    "ioh": "bbob",
    "cocoex": "bbob",
    "plotly": "viz",
    "pymoo": "moo",
    "moocore": "moo",
    "mo_gymnasium": "moo",
    "morl_baselines": "morl",
}


def installed(module: str) -> bool:
    """True when the top-level package of ``module`` can be imported (nothing is imported)."""
    try:
        return importlib.util.find_spec(module.split(".")[0]) is not None
    except (ImportError, ValueError):  # a broken or half-removed package counts as missing
        return False


def missing_message(what: str, module: str) -> str:
    """``"<what> needs the 'rl' extra (torch is not installed): pip install 'uavplan[rl]'"``."""
    extra = EXTRA_OF.get(module.split(".")[0])
    if extra is None:
        return f"{what} needs {module!r}, which is not installed"
    return f"{what} needs the {extra!r} extra ({module} is not installed): pip install 'uavplan[{extra}]'"


def require(what: str, *modules: str) -> None:
    """Raise :class:`~baselines.errors.MissingExtra` naming the extra of the first of ``modules``
    that is not installed; ``what`` says who needs it (``"--algo ppo"``)."""
    for module in modules:
        if not installed(module):
            raise MissingExtra(missing_message(what, module))
