#!/usr/bin/env bash
# The Python package against the CLI and Mitsuba 3, and Material.eval against criterion:
#   bash bench/python/run.sh [--runs N] [--no-doc]
# Sets up bench/peers/.venv (Mitsuba, numpy; bench/peers/setup.sh), builds the release CLI and the reflet
# wheel into it, and runs bench.py, which writes its section of docs/benchmarks.md.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
bash "$repo/bench/peers/setup.sh"
venv="$repo/bench/peers/.venv"
"$venv/bin/python" -m pip install --quiet "maturin==1.16.0"
cd "$repo"
cargo build --locked --release -p reflet-cli
rm -rf target/bench-wheels
"$venv/bin/maturin" build --locked --release --quiet -m crates/reflet-py/Cargo.toml --out target/bench-wheels \
  --interpreter "$venv/bin/python"
"$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps target/bench-wheels/reflet-*.whl
export DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1
exec "$venv/bin/python" "$here/bench.py" "$@"
