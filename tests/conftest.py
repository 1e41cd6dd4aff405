"""The test session's shared set-up: what lets ``make test`` run on both cores (pytest-xdist,
``-n 2 --dist loadgroup``) as it runs in one process. A plain ``pytest`` run (no ``-n``) is unchanged.

* Before xdist starts its workers, the controller fills numba's disk cache
  (:func:`uavplan_env.warmup.fill_cache`, two processes at once). On a fresh clone (an empty cache)
  each worker would otherwise compile every kernel at the same time, about 160 s of wall time each;
  the fill takes the longest part's time (about 85 s) and the workers then load the kernels. Its
  time is on its own line (``compiling numba kernels ... done, 7 kernels in S s (2 processes)``):
  pytest's closing line counts from after it.
* Tests that share something across a process boundary run in one worker, one after the other
  (an ``xdist_group``): those marked ``ray`` (each starts a local Ray cluster of 2 CPUs, which two
  workers would start side by side), and the modules of :data:`ONE_WORKER`.
* numba keeps its default thread count (the machine's 2 cores) in each worker: the threaded cost
  kernel (``fleet_parallel``) only runs with more than one thread, and tests check it against the
  serial one; two workers' threads then share 2 cores for the few calls that take that path.

Every other test writes only under its own ``tmp_path`` (or a folder it made and changed into),
and the hypothesis example database (``.hypothesis/``, directory-based) takes concurrent writers.
"""

from __future__ import annotations

import sys

import pytest

#: Modules whose tests run in one worker, with why. A module-scoped fixture that runs minutes of work
#: would otherwise run once in each worker that gets one of the module's tests.
ONE_WORKER = {
    "test_wheel.py": "pip builds the wheel in the source tree (its build/ and egg-info): one build at a time",
    "test_core_install.py": "its module fixture runs a dozen core-only CLI calls in a subprocess",
    "test_versus.py": "its module fixture runs a bench versus sweep",
    "test_bbob.py": "its module fixture runs a bench bbob sweep",
    "test_rl_train.py": "its module fixture trains PPO",
    "test_flight_export.py": "its module fixtures plan and fly reference paths",
    "test_flight_fly.py": "its module fixture plans a flight",
}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.get_closest_marker("ray") is not None:
            item.add_marker(pytest.mark.xdist_group("ray"))
        elif item.path.name in ONE_WORKER:
            item.add_marker(pytest.mark.xdist_group(item.path.stem))


def pytest_sessionstart(session: pytest.Session) -> None:
    """In xdist's controller (before its own hook starts the workers): fill numba's cache. A failure
    only costs time (the workers compile what is missing), so it is one line, not an error."""
    config = session.config
    if hasattr(config, "workerinput") or not config.pluginmanager.hasplugin("dsession"):
        return  # a worker, or a run without xdist
    from uavplan_env.warmup import fill_cache

    try:
        fill_cache(processes=2, file=sys.stderr)
    except RuntimeError as exc:
        print(f"{exc} (the workers compile what is missing)", file=sys.stderr)
