"""Algorithm names -> classes, imported lazily so one broken or slow module costs nothing elsewhere.

Three groups of names:

* the paper's eight (:data:`PAPER`, in its table order, SDSCHO first): the default algorithm list
  of the benchmark sweeps that reproduce the paper's tables;
* ``cmaes``: our own CMA-ES (:mod:`optimizers.cmaes`), always available;
* adapters to optional libraries (:data:`OPTIONAL`): ``pycma`` (pycma's CMAEvolutionStrategy,
  extra ``cma``) and ``ngopt`` (nevergrad's NGOpt, extra ``nevergrad``). They are listed by
  :func:`available` only when their library is installed; ``get``/``create`` without it raise
  :class:`MissingLibraryError` naming the extra to install.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import Any

import numpy as np

from optimizers.base import Optimizer
from optimizers.errors import MissingLibraryError

# name -> "module:Class"; every class subclasses optimizers.base.Optimizer
_ALGORITHMS: dict[str, str] = {
    "sdscho": "optimizers.sdscho:SDSCHO",
    "scho": "optimizers.scho:SCHO",
    "mscho": "optimizers.mscho:MSCHO",
    "pso": "optimizers.pso:PSO",
    "woa": "optimizers.woa:WOA",
    "aoa": "optimizers.aoa:AOA",
    "saoa": "optimizers.saoa:SAOA",
    "maoa": "optimizers.maoa:MAOA",
    "cmaes": "optimizers.cmaes:CMAES",
}
PAPER: tuple[str, ...] = ("sdscho", "scho", "mscho", "pso", "woa", "aoa", "saoa", "maoa")

# name -> ("module:Class", the library's import name, the pip extra of uavplan that installs it)
OPTIONAL: dict[str, tuple[str, str, str]] = {
    "pycma": ("optimizers.adapters:PyCMA", "cma", "cma"),
    "ngopt": ("optimizers.adapters:NGOpt", "nevergrad", "nevergrad"),
}

__all__ = ["PAPER", "OPTIONAL", "MissingLibraryError", "available", "paper_algorithms", "get", "create"]


def _installed(library: str) -> bool:
    return importlib.util.find_spec(library) is not None


def available() -> list[str]:
    """Every usable name: the paper's eight (table order), ``cmaes``, then each installed adapter."""
    return list(_ALGORITHMS) + [name for name, (_, lib, _) in OPTIONAL.items() if _installed(lib)]


def paper_algorithms() -> list[str]:
    """The paper's eight algorithms in its table order (the sweeps' default list)."""
    return list(PAPER)


def get(name: str) -> type[Optimizer]:
    """The optimizer class registered under ``name`` (case-insensitive).

    Raises ``ValueError`` listing the valid names for an unknown name, and
    :class:`MissingLibraryError` for an adapter whose library is not installed.
    """
    key = name.lower() if isinstance(name, str) else None
    if key in OPTIONAL:
        target, lib, extra = OPTIONAL[key]
        if not _installed(lib):
            raise MissingLibraryError(
                f"algorithm {key!r} needs the optional library {lib!r}, which is not "
                f"installed: pip install 'uavplan[{extra}]'"
            )
    elif key in _ALGORITHMS:
        target = _ALGORITHMS[key]
    else:
        raise ValueError(
            f"unknown algorithm {name!r}; valid names: {', '.join(available())}"
            + "".join(
                f" ({n} needs pip install 'uavplan[{e}]')" for n, (_, lib, e) in OPTIONAL.items() if not _installed(lib)
            )
        )
    module, cls = target.split(":")
    return getattr(importlib.import_module(module), cls)


def create(
    name: str,
    lower: Any,
    upper: Any,
    pop_size: int | None = None,
    max_iter: int | None = None,
    seed: int | np.random.Generator | None = None,
    max_evals: int | None = None,
    dim: int | None = None,
    init: Any = None,
    **params: Any,
) -> Optimizer:
    """Instantiate algorithm ``name``; see :class:`optimizers.base.Optimizer` for the arguments
    (``init``: starting points (k, dim), k <= pop_size, the module docstring of :mod:`optimizers.base`)."""
    return get(name)(
        lower, upper, pop_size=pop_size, max_iter=max_iter, seed=seed, max_evals=max_evals, dim=dim, init=init, **params
    )
