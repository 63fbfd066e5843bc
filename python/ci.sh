#!/usr/bin/env bash
# The Python package's tests (`python/tests`), as CI runs them: a fresh virtual
# environment in target/pyenv (CARGO_TARGET_DIR/pyenv when that is set), the package
# with its test extras installed by
# `pip install ./python[test]` (pip fetches maturin and builds the extension), the
# `deform` binary the tests compare with, then pytest. `.ci/run` calls this after the
# Rust tests. PYTHON picks the interpreter (default python3, >= 3.9).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
TARGET=${CARGO_TARGET_DIR:-$PWD/target}
VENV=$TARGET/pyenv
"$PY" --version
rm -rf "$VENV"
"$PY" -m venv "$VENV"
# The `deform` binary the tests compare with. The same build as `cargo test --workspace
# --release` (nothing to do after it; a narrower `cargo build -p deform-cli` would
# resolve other features and rebuild the dependencies).
cargo test --workspace --release --no-run
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "./python[test]"
export DEFORM_BIN="$TARGET/release/deform"
# Ray: no usage reporting, and no dashboard in the tests (ray.init in test_sweep.py).
export RAY_USAGE_STATS_ENABLED=0
# From the repository root, so that `import deform` is the installed package and not
# the source folder python/deform (which lacks the compiled extension).
exec "$VENV/bin/python" -m pytest python/tests -p no:cacheprovider -ra
