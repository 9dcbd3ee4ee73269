#!/usr/bin/env bash
# Material.eval from Python against criterion's eval, interleaved (criterion, Python, criterion, Python):
#   bash bench/python/eval_ab.sh        (after bench/python/run.sh, which builds both)
#   PYTHON=target/python-venv/bin/python bash bench/python/eval_ab.sh   (any interpreter with the wheel)
# Criterion's figure is its iteration (256 calls) / 256; Python's is one call on 10^6 pairs / 10^6, one thread.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$repo"
python=${PYTHON:-bench/peers/.venv/bin/python}
bench=$(realpath "$(ls target/release/deps/bsdf-* | grep -v '\.d$' | head -1)")
for _ in 1 2; do
  (cd bench/micro && "$bench" --bench '^(lambert|cook\-torrance seed|conductor gold)/eval$' 2>/dev/null |
    grep -E "/eval +time" |
    awk '{n=$0; sub(/ +time:.*/,"",n); split($0,a,"["); split(a[2],b," "); printf "criterion %s %.2f ns/pair\n", n, b[3]*(b[4]=="ms"?1e6:b[4]=="µs"?1000:1)/256}')
  RAYON_NUM_THREADS=1 "$python" bench/python/eval_numpy.py
done
