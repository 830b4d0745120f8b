# paretoswarm — the two quick-start commands are `make demo` and `make test`.
# uv is bootstrapped into .tools/ when it is not on PATH (needs only python3 with venv + pip).

SHELL := /bin/bash
PYTHON ?= python3
UV := $(shell command -v uv 2>/dev/null)
ifeq ($(UV),)
UV := .tools/bin/uv
endif

.PHONY: demo test test-rust test-python bench fuzz fuzz-cli develop lint format sync clean docs

demo: sync
	$(UV) run --locked paretoswarm demo

test: test-rust test-python

# Both crates named, so that the build resolves the host's proc-macro features as maturin's
# build of the extension does and `sync` reuses every dependency compiled here.
test-rust:
	cargo test --locked --release -p paretoswarm-core -p paretoswarm-py

# On as many processes as there are cores, at most four (pytest-xdist): the suite is mostly
# single-threaded Python, and on CI's two cores one process took 325 s of its 10 minutes, two 205 s.
PYTEST_WORKERS ?= auto
test-python: sync
	$(UV) run --locked pytest -q -n $(PYTEST_WORKERS) --maxprocesses=4

# The sweeps of bench/specs/ (paretoswarm sweep), the A* and force-method scripts, then the
# CSVs under bench/results/ and the README's tables, each naming the machine.
bench: sync
	$(UV) run --locked python bench/run.py

# Coverage-guided fuzzing (atheris) of every reader, FUZZ_RUNS inputs each (or FUZZ_SECONDS
# each, whichever ends first); 2 GB and 10 s per input at most. New inputs collect in
# .fuzz/<reader>; the seed corpus in the repository is tests/fuzz/corpus/<reader>. Then the
# hostile command-line runs of tests/fuzz/fuzz_cli.py (every command, in subprocesses; the
# outcomes in .fuzz/cli.json), failing on a failure outside the files being restructured.
FUZZ_READERS := thesis_map movingai_map movingai_scen voxel_map voxel_scen any_map scenario plan front
FUZZ_RUNS ?= 1000000
FUZZ_SECONDS ?= 0

fuzz: sync
	@for reader in $(FUZZ_READERS); do \
		mkdir -p .fuzz/$$reader; \
		$(UV) run --locked python tests/fuzz/fuzz_readers.py $$reader -runs=$(FUZZ_RUNS) \
			-max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
			-artifact_prefix=.fuzz/$$reader- .fuzz/$$reader tests/fuzz/corpus/$$reader > .fuzz/$$reader.log 2>&1 \
			|| { tail -n 40 .fuzz/$$reader.log; echo "fuzz $$reader FAILED (log: .fuzz/$$reader.log)"; exit 1; }; \
		echo "fuzz $$reader: $$(grep -E '^stat::number_of_executed_units' .fuzz/$$reader.log | grep -oE '[0-9]+$$') inputs," \
			"$$(grep -E '^stat::peak_rss_mb' .fuzz/$$reader.log | grep -oE '[0-9]+$$') MB peak, no failure"; \
	done
	$(MAKE) --no-print-directory fuzz-cli

fuzz-cli: sync
	$(UV) run --locked python tests/fuzz/fuzz_cli.py --report .fuzz/cli.json

lint: sync
	cargo fmt --all --check
	cargo clippy --locked --workspace --all-targets -- -D warnings
	$(UV) run --locked ruff check python tests bench
	$(UV) run --locked ruff format --check python tests bench

format: sync
	cargo fmt --all
	$(UV) run --locked ruff format python tests bench
	$(UV) run --locked ruff check --fix python tests bench

# The documentation site (docs/*.md, mkdocs.yml) into target/site/; --strict fails on a broken link.
docs: sync
	NO_MKDOCS_2_WARNING=1 $(UV) run --locked mkdocs build --strict

# Rebuild the extension in place (release); maturin's --uv needs uv on PATH.
develop: sync
	PATH="$(abspath $(dir $(UV))):$$PATH" $(UV) run --locked maturin develop --uv -r

sync: $(UV)
	$(UV) sync --locked

.tools/bin/uv:
	$(PYTHON) -m venv .tools
	.tools/bin/python -m pip install --quiet --disable-pip-version-check "uv>=0.9"

clean:
	cargo clean
	rm -rf .venv .tools .fuzz python/paretoswarm/*.so
