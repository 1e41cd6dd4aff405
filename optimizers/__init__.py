"""Population metaheuristics minimising a batched objective on a box, and classic benchmark functions.

Knows nothing about UAVs. ``minimize`` is the convenience loop; every algorithm is also an
ask/tell object (``create(name, lower, upper, ...)``). ``available()`` lists every usable name
(the paper's eight, ``cmaes`` and the installed library adapters ``pycma``/``ngopt``);
``paper_algorithms()`` the paper's eight.
"""

from optimizers.base import Optimizer
from optimizers.minimize import minimize
from optimizers.registry import MissingLibraryError, available, create, get, paper_algorithms

__all__ = ["MissingLibraryError", "Optimizer", "available", "create", "get", "minimize", "paper_algorithms"]
