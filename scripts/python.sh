#!/usr/bin/env bash
# The Python package, as a user gets it: a fresh venv, `pip install ./python`,
# then its tests (pytest) and the examples. Reuses $CARGO_TARGET_DIR (default
# target/) so the Rust build is shared with the rest of CI.
#
#   scripts/python.sh        # the whole of it (makes the venv unless `deps` did)
#   scripts/python.sh deps   # only a fresh venv with the package's dependencies
#                            # from PyPI (CI runs it beside the Rust build)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
venv="$CARGO_TARGET_DIR/python-venv"

# What pyproject.toml's dependencies and the extras used here (test, pandas,
# plot) bring; `pip install ./python[...]` below then only builds the package.
deps() {
  rm -rf "$venv"
  python3 -m venv "$venv"
  # --no-compile: this runs beside the Rust build, and byte-compiling every
  # module of numpy, pandas and matplotlib up front was half its CPU time
  # (12 of 23 s); Python compiles what the tests import as they import it.
  "$venv/bin/pip" install --quiet --no-compile --upgrade pip
  # maturin, the build backend: its wheel is then in pip's cache for the build.
  "$venv/bin/pip" install --quiet --no-compile numpy pandas matplotlib pytest maturin
  touch "$venv/.deps"
}

if [ "${1:-}" = deps ]; then
  deps
  exit
fi
# A venv that `deps` just made serves one run: the next starts fresh again.
[ -e "$venv/.deps" ] || deps
rm -f "$venv/.deps"
# The package and what its tests and examples use (pandas and matplotlib are optional extras).
echo "python.sh: pip install ./python"
"$venv/bin/pip" install --quiet --no-compile "./python[test,pandas,plot]"
# The CLI the tests compare against (built from this checkout).
cargo build --release --quiet --bin nsbsim
export NSBSIM_BIN="$CARGO_TARGET_DIR/release/nsbsim"
# From outside the source tree, so `import nsbsim` is the installed package.
# One line per test (-v), so a run that dies names the test it died in; a
# test still running after 120 s prints every thread's stack (faulthandler).
echo "python.sh: pytest"
(cd python/tests && "$venv/bin/python" -m pytest -v -p no:cacheprovider -o faulthandler_timeout=120 .) ||
  { rc=$?; echo "python.sh: pytest exited with status $rc"; exit "$rc"; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "python.sh: examples"
MPLBACKEND=Agg "$venv/bin/python" examples/python/sweep_gain.py --out "$out" --quick
"$venv/bin/python" examples/python/custom_law.py --out "$out" --quick
