# The two commands of the README. Each does its own set-up on a fresh machine (Rust toolchain,
# Python 3.11 with pip) and skips the steps that are already done on a second run.
#   make demo   set up, then run the main job on the shipped default
#   make test   set up, then cargo test and pytest

PYTHON   ?= python3
VENV     := .venv
PY       := $(VENV)/bin/python
# Builds are cached outside the checkout, so a fresh clone on the same machine reuses them.
export CARGO_TARGET_DIR ?= $(HOME)/.cache/r2s2r/target
export PIP_CACHE_DIR ?= $(HOME)/.cache/r2s2r/pip
# cargo test and maturin must see the same interpreter, or pyo3 rebuilds between them.
export PYO3_PYTHON := $(abspath $(PY))

RUST_SRC := $(shell find env bindings -name '*.rs' -o -name 'Cargo.toml' -o -name 'pyproject.toml' 2>/dev/null) Cargo.toml Cargo.lock

.PHONY: demo test setup lint bench clean

demo: setup
	$(VENV)/bin/r2s2r demo --out out/demo

test: setup
	cargo test --workspace --release -q
	$(VENV)/bin/pytest -q --durations=15 tests

setup: $(VENV)/.agents

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(VENV)/.requirements: requirements.txt | $(PY)
	$(PY) -m pip install -q -r requirements.txt
	touch $@

$(VENV)/.extension: $(VENV)/.requirements $(RUST_SRC)
	cd bindings && VIRTUAL_ENV=$(abspath $(VENV)) $(abspath $(VENV))/bin/maturin develop --profile wheel -q
	touch $@

# The agents are their own distribution (r2s2r-agents), installed editable beside r2s2r; their
# dependencies are pinned in requirements.txt.
$(VENV)/.agents: $(VENV)/.extension agents/pyproject.toml
	$(PY) -m pip install -q --no-deps --no-build-isolation -e ./agents
	touch $@

lint: setup
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -q -- -D warnings
	$(VENV)/bin/ruff check bindings/python agents tests
	$(VENV)/bin/ruff format --check bindings/python agents tests

bench: setup
	$(VENV)/bin/r2s2r bench objects

clean:
	rm -rf $(VENV) out
