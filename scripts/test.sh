#!/usr/bin/env bash
# Install the package with its test extras, then run every check. Used by the README and by .ci/run.
set -euo pipefail
cd "$(dirname "$0")/.."
python -m pip install --quiet --upgrade pip
python -m pip install --quiet -e ".[test]"
cargo fmt --all --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace
ruff check python tests
ruff format --check python tests
mypy
python -m mypy.stubtest needlers._core
python -m pytest -q
