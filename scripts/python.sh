#!/usr/bin/env bash
# The Python package, as a user gets it: a fresh venv, `pip install ./python`,
# then its tests (pytest) and the examples. Reuses $CARGO_TARGET_DIR (default
# target/) so the Rust build is shared with the rest of CI.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
venv="$CARGO_TARGET_DIR/python-venv"
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
# The package and what its tests and examples use (pandas and matplotlib are optional extras).
"$venv/bin/pip" install --quiet "./python[test,pandas,plot]"
# The CLI the tests compare against (built from this checkout).
cargo build --release --quiet --bin nsbsim
export NSBSIM_BIN="$CARGO_TARGET_DIR/release/nsbsim"
# From outside the source tree, so `import nsbsim` is the installed package.
(cd python/tests && "$venv/bin/python" -m pytest -q -p no:cacheprovider .)
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
MPLBACKEND=Agg "$venv/bin/python" examples/python/sweep_gain.py --out "$out" --quick
"$venv/bin/python" examples/python/custom_law.py --out "$out" --quick
