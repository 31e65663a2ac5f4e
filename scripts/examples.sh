#!/usr/bin/env bash
# Runs examples/custom_controller.rs on a shipped world (shortened) and checks
# that nsbsim's own `check` and `report` read its log. CI: scripts/examples.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
sed 's/^duration = .*/duration = 20.0/' worlds/paper-obstacles.toml >"$out/world.toml"
cargo run --release --quiet --example custom_controller -- "$out/world.toml" "$out/pd.mcap"
cargo run --release --quiet -- check "$out/pd.mcap" || test $? -eq 1 # a failed check is a verdict, not a crash
cargo run --release --quiet -- report "$out/pd.mcap" -o "$out/report"
test -s "$out/report/index.html"
echo "examples: ok"
