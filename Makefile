# paretoswarm — the two quick-start commands are `make demo` and `make test`.
# uv is bootstrapped into .tools/ when it is not on PATH (needs only python3 with venv + pip).

SHELL := /bin/bash
PYTHON ?= python3
UV := $(shell command -v uv 2>/dev/null)
ifeq ($(UV),)
UV := .tools/bin/uv
endif

.PHONY: demo test test-rust test-python bench lint format sync clean

demo: sync
	$(UV) run --locked paretoswarm demo

test: test-rust test-python

test-rust:
	cargo test --locked --release -p paretoswarm-core

test-python: sync
	$(UV) run --locked pytest -q

# The sweeps of bench/specs/ (paretoswarm sweep), the A* and force-method scripts, then the
# CSVs under bench/results/ and the README's tables, each naming the machine.
bench: sync
	$(UV) run --locked python bench/run.py

lint: sync
	cargo fmt --all --check
	cargo clippy --locked --workspace --all-targets -- -D warnings
	$(UV) run --locked ruff check python tests bench
	$(UV) run --locked ruff format --check python tests bench

format: sync
	cargo fmt --all
	$(UV) run --locked ruff format python tests bench
	$(UV) run --locked ruff check --fix python tests bench

sync: $(UV)
	$(UV) sync --locked

.tools/bin/uv:
	$(PYTHON) -m venv .tools
	.tools/bin/python -m pip install --quiet --disable-pip-version-check "uv>=0.9"

clean:
	cargo clean
	rm -rf .venv .tools python/paretoswarm/*.so
