#!/usr/bin/env bash
# Builds and runs every check and test of nonholo on a fresh machine (the README's test command;
# .ci/run calls it). Installs what it needs: the Python package with its test extra.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never

step() { printf '\n==> %s\n' "$*"; }

step "Rust format"
cargo fmt --all -- --check

step "Rust lints (every crate, every target)"
cargo clippy --workspace --all-targets -- -D warnings

step "Rust tests (core, mpc, sim, benches crate)"
cargo test
cargo run -q -p nonholo-sim --example batch_rollout

step "Rust API docs (every intra-doc link resolves)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace

step "no_std build of the core"
cargo build -p nonholo --no-default-features
cargo build -p nonholo --no-default-features --features alloc

step "Python package (release build of the extension) + test tools"
python3 -m pip install --quiet maturin
python3 -m pip install --quiet --no-build-isolation -e ".[test]"

step "Python lints"
python3 -m ruff check python tests benches examples fuzz
python3 -m ruff format --check python tests benches examples fuzz

step "Type stubs of the native module"
allow=(); [ -f tests/stubtest_allowlist.txt ] && allow=(--allowlist tests/stubtest_allowlist.txt)
python3 -m mypy.stubtest nonholo._native "${allow[@]}"

step "Python tests"
# The property suites' derandomized profile (tests/conftest.py); HYPOTHESIS_PROFILE=long for the long run.
export HYPOTHESIS_PROFILE="${HYPOTHESIS_PROFILE:-ci}"
python3 -m pytest -q tests
