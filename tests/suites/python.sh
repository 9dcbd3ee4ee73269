#!/usr/bin/env bash
# The Python package's suite (crates/reflet-py): a virtual environment under target/ with maturin, numpy,
# pytest, tqdm and dask[distributed] (reflet.distributed's tests run a LocalCluster) from PyPI, the release CLI (which the tests compare with), the wheel built from the
# checkout and installed into the environment, then pytest.
#   bash tests/suites/python.sh [PYTEST ARGS]      (tests/all.sh runs it; PYTHON=python3.12 picks the interpreter)
#   bash tests/suites/python.sh --setup            only the environment (tests/all.sh runs this in the
#                                                  background while the Rust suite compiles)
# The wheel is built with the workspace's release profile in the workspace's target/, so it reuses the
# library's release build that the CLI's build just made (only the extension crate itself is compiled).
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/python-venv
python=${PYTHON:-python3}
wanted="maturin==1.16.0 numpy pytest tqdm dask[distributed]"
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
if [ "$(cat "$venv/.installed" 2>/dev/null)" != "$wanted" ]; then
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  # shellcheck disable=SC2086
  set -f  # dask[distributed] is a requirement, not a glob
  "$venv/bin/python" -m pip install --quiet $wanted
  set +f
  echo "$wanted" > "$venv/.installed"
fi
[ "${1:-}" = --setup ] && exit 0
# The CLI with the features the Rust suite built it with (tests/all.sh exports them), so it is not rebuilt.
cargo build --locked --release -p reflet-cli ${REFLET_CLI_FEATURES:+--features "$REFLET_CLI_FEATURES"}
rm -rf target/wheels
"$venv/bin/maturin" build --locked --release --quiet -m crates/reflet-py/Cargo.toml --out target/wheels \
  --interpreter "$venv/bin/python"
"$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps target/wheels/reflet-*.whl
# Run from the tests' folder, so that `import reflet` is the installed wheel, not the source tree.
cd crates/reflet-py/tests
REFLET_CLI="$OLDPWD/target/release/reflet" REFLET_REPO="$OLDPWD" "$OLDPWD/$venv/bin/python" -m pytest -q -p no:cacheprovider "$@"
