#!/usr/bin/env bash
# reflet.distributed against the local render, on this machine's cores:
#   bash bench/distributed/run.sh [--runs N] [--no-doc]
# Uses the Python suite's environment (target/python-venv, with dask[distributed]; tests/suites/python.sh
# sets it up and installs the wheel built from the checkout), then runs bench.py, which writes its section
# of docs/benchmarks.md.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
cd "$repo"
bash tests/suites/python.sh -q -k test_split_covers_the_passes_in_order test_distributed.py
exec target/python-venv/bin/python "$here/bench.py" "$@"
