# Juggler: the two commands. Both set the workspace up first (idempotent, seconds when done).
#   make demo   run the main job
#   make test   run the test suite
.PHONY: setup demo test lint bench clean

VENV := .venv
PY := $(VENV)/bin/python

setup:
	@bash scripts/setup.sh

demo: setup
	@$(PY) -m juggler_bringup.demo

test: setup lint
	@$(PY) -m pytest -q

# ruff (ruff.toml): lint and import order, line length 100; `make test` runs it first.
lint: setup
	@$(VENV)/bin/ruff check .

bench: setup
	@$(PY) -m juggler_sim.bench

clean:
	rm -rf build $(VENV)
