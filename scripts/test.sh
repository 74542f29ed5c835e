#!/usr/bin/env bash
# Install the package with its test extras, then run every check. Used by the README and by .ci/run.
# Each check prints its wall time, so a slow one is easy to spot.
set -euo pipefail
cd "$(dirname "$0")/.."

run() {
    local started=$SECONDS
    echo "== $*"
    "$@"
    echo "== done in $((SECONDS - started)) s: $*"
}

run python -m pip install --quiet --upgrade pip
# Verbose: the Rust build's progress (one line per crate compiled) instead of minutes of silence.
run python -m pip install --verbose -e ".[test]"
run cargo fmt --all --check
run cargo clippy --workspace --all-targets -- -D warnings
# Release profile: the tests reuse the dependencies the package build above compiled (a dev build would
# compile faer, clarabel and nalgebra a second time).
run cargo test --workspace --release
run ruff check python tests
run ruff format --check python tests
run mypy
run python -m mypy.stubtest needlers._core
run python -m pytest -q
