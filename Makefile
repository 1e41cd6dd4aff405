# The two set-up commands of the README: `make demo` and `make test`.
# Both create or refresh .venv themselves (re-installed whenever pyproject.toml changes).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# torch==2.13.0 is pinned in the `rl` extra: a plain `torch` would pull a multi-GB CUDA build.
EXTRAS ?= rl,ray,dev,cma,nevergrad,viz,zoo,marl,ompl,bbob,geo,fly,moo,morl

.PHONY: demo test test-slow lint venv bench-cost bench-optimizers bench-env figures clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[$(EXTRAS)]'
	case ',$(EXTRAS),' in *,marl,*) $(BIN)/python -m pip install --quiet --no-deps benchmarl==1.5.2 ;; esac  # see the marl extra
	touch $(STAMP)

venv: $(STAMP)

## The main job: SDSCHO plans the default scenario; writes out/demo/result.json, path.png, top.png and
## fleet.gif (the flight on the shared clock, 10 fps, 10 s)
demo: $(STAMP)
	$(BIN)/uavplan plan --scenario paper-single --algorithm sdscho --seed 0 --pop-size 30 --iterations 300 --out out/demo --animate

## The default test suite (slow tests excluded; ~10 minutes on 2 cores at most), on both cores with
## pytest-xdist (tests/conftest.py: numba's cache filled once before the workers start; the tests that
## share a resource in one worker). `make test TEST_WORKERS=0` runs it in one process.
TEST_WORKERS ?= 2
PYTEST_XDIST  = -n $(TEST_WORKERS) --dist loadgroup
test: $(STAMP)
	$(BIN)/python -m pytest -q $(PYTEST_XDIST)

## Lint, format and types (run by .ci/run before the tests): ruff check, ruff format --check, mypy
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow $(PYTEST_XDIST)

## The README's pictures in docs/figures: make demo's plan, the three-UAV fleet (and its GIF), a
## convergence and a box plot of the sweep in docs/data/single
figures: $(STAMP)
	$(BIN)/python scripts/make_figures.py

bench-cost: $(STAMP)
	$(BIN)/python scripts/bench_cost.py --against fc2171e

bench-optimizers: $(STAMP)
	$(BIN)/python scripts/bench_optimizers.py

bench-env: $(STAMP)
	$(BIN)/python scripts/bench_env.py --rounds 5

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis
