# Two commands do all set-up: `make demo` (default scene and its figure) and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.docs-installed
# the compiled kernels of the first runs, in the disk cache (numerics/jit_cache.py):
# compiled again whenever the compiled code's sources change
KERNELS := $(VENV)/.kernels-cached
KERNEL_SOURCES := $(wildcard bundling_pde/model/*.py bundling_pde/numerics/*.py) bundling_pde/solve/warmup.py

.PHONY: demo test docs lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

$(KERNELS): $(STAMP) $(KERNEL_SOURCES)
	@echo "compiling kernels, once (two or three minutes of CPU time; later runs load them from the disk cache)"
	$(BIN)/python -m bundling_pde.solve.warmup  # the compiled engine's step loops
	$(BIN)/bundling-pde steady scenes/two_filaments.toml --error > /dev/null
	$(BIN)/bundling-pde steady scenes/two_filaments_nonlocal.toml --grid-points 32 > /dev/null
	touch $(KERNELS)

demo: $(KERNELS)
	$(BIN)/python scripts/default_scene.py

test: $(KERNELS)
	$(BIN)/ruff check bundling_pde tests scripts benchmarks docs
	$(BIN)/python -m pytest -q --runslow -n auto  # pytest-xdist: one worker a core

# the documentation site, docs/_build/html/index.html (opens from file://, no server)
$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(BIN)/pip install --quiet -e ".[test,docs]"
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(BIN)/python -m sphinx -b html -W --keep-going -q docs docs/_build/html
	@echo "open docs/_build/html/index.html"

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_solvers.py

clean:
	rm -rf $(VENV) build *.egg-info docs/_build docs/api/generated
