# The two entry points of the README: `make demo` and `make test`. Both start from a fresh
# clone with only the Rust toolchain, Python >= 3.10 and pip.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PIP    := $(BIN)/python -m pip --disable-pip-version-check
DEMO_OUT ?= out

.PHONY: demo test test-browser rerun-screenshot venv develop develop-dev rust-checks nostd python-checks bench clean

## demo: set up, build in release mode, run the closed-loop helix experiment
demo: develop
	$(BIN)/pathfollow simulate helix --out $(DEMO_OUT)/helix
	@echo
	@echo "Open the log in Rerun (3D view, plots, the run's Table I):"
	@echo "  $(BIN)/pathfollow replay $(DEMO_OUT)/helix/run.mcap --rerun --spawn"

## test: set up, then every check the CI runs
test: rust-checks nostd develop-dev python-checks
# A fresh clone builds once: incremental caches would only take disk (1.5 GB).
test: export CARGO_INCREMENTAL = 0

$(VENV)/.created:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet "maturin>=1.9.4,<2"
	touch $@

venv: $(VENV)/.created

# `maturin develop` is incremental (cargo), so running it every time is cheap.
develop: venv
	$(BIN)/maturin develop --release --extras plot,log,rerun

develop-dev: venv
	$(BIN)/maturin develop --release --extras dev

# Property tests run with fixed seeds here (proptest's PROPTEST_RNG_SEED, hypothesis's "ci"
# profile) so that CI is reproducible; plain `cargo test` and `pytest` draw fresh cases each run.
PROPTEST_SEED ?= 20261214

rust-checks:
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
	PROPTEST_RNG_SEED=$(PROPTEST_SEED) cargo test --workspace
	RUSTDOCFLAGS="-D warnings" cargo doc -p pathfollow-core --no-deps

# The no_std proof: a #![no_std] crate with its own panic handler that calls the controller.
# Anything in the dependency graph that links std makes it fail with a duplicate `panic_impl`.
# The core's own no_std builds are linted (a warning there, e.g. an import only std uses, fails).
nostd:
	cargo check --manifest-path ci/nostd-check/Cargo.toml
	cargo check --manifest-path ci/nostd-check/Cargo.toml --features alloc
	cargo clippy -p pathfollow-core --no-default-features -- -D warnings
	cargo clippy -p pathfollow-core --no-default-features --features alloc -- -D warnings

python-checks:
	$(BIN)/python -m mypy.stubtest pathfollow._pathfollow
	$(BIN)/python -m mypy python/pathfollow tests
	HYPOTHESIS_PROFILE=ci $(BIN)/python -m pytest -m "not browser"

## test-browser: Rerun's web viewer in headless Chromium (needs Debian's chromium; .ci/run
## installs it), a separate step of .ci/run; screenshots in out/test-artifacts/
test-browser: develop-dev
	PATHFOLLOW_BROWSER_TESTS=1 $(BIN)/python -m pytest -m browser tests/test_viewers_browser.py

## rerun-screenshot: the README's picture, from the demo's log (run `make demo` first)
rerun-screenshot: develop-dev
	$(BIN)/pathfollow replay $(DEMO_OUT)/helix/run.mcap --quiet --rerun $(DEMO_OUT)/helix/run.rrd
	$(BIN)/python tests/rerun_browser.py $(DEMO_OUT)/helix/run.rrd docs/rerun_helix.png

bench:
	cargo bench -p pathfollow-benches

## study-acceptance: issue 12's ensembles (Table I for every disturbance set and slip strategy,
## the beaker scale that reaches the paper's errors) into docs/study/; minutes, not in make test
.PHONY: study-acceptance
study-acceptance: develop-dev
	$(BIN)/python benches/study_acceptance.py all

clean:
	rm -rf $(VENV) target ci/nostd-check/target $(DEMO_OUT)
