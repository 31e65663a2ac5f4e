#!/usr/bin/env bash
# nsbsim's swarm worlds beside ORCA (RVO2 through PyPI's `pyrvo`) on the same
# agents and obstacles, in one run: see scripts/orca_compare.py for how ORCA
# mirrors each world. Makes a venv under $CARGO_TARGET_DIR (default target/),
# installs pyrvo there, builds nsbsim (release) and prints one table.
# Usage: scripts/orca-compare.sh [WORLD...]   (default the two swarm worlds)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
venv="$CARGO_TARGET_DIR/orca-venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet pyrvo
cargo build --release --quiet --bin nsbsim
worlds=("$@")
if [ ${#worlds[@]} -eq 0 ]; then
    worlds=(worlds/swarm-1k.toml worlds/swarm-10k.toml)
fi
"$venv/bin/python" scripts/orca_compare.py "$CARGO_TARGET_DIR/release/nsbsim" "${worlds[@]}"
