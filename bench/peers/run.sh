#!/usr/bin/env bash
# Run a peer benchmark: `bash bench/peers/run.sh seed [options]`.
#
#   seed     reflet against Mitsuba 3 on the seed's figures (seed_figures.py; --help for options)
#   cornell  reflet against Mitsuba 3 on the Cornell box, equal spp and equal time (cornell.py)
#   bvh      reflet's BVH against Embree 4 (embreex) and obvhs on the same rays (bvh.py)
#   mitsuba-scenes  Mitsuba 3's own scenes (mitsuba-data, --data DIR) read by reflet and by Mitsuba (mitsuba_scenes.py)
#
# Sets up bench/peers/.venv first (setup.sh, fast when already done).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

usage() { sed -n '2,8p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }

[[ $# -ge 1 ]] || usage
benchmark="$1"
shift

case "$benchmark" in
    seed) script="$here/seed_figures.py" ;;
    cornell) script="$here/cornell.py" ;;
    bvh) script="$here/bvh.py" ;;
    mitsuba-scenes) script="$here/mitsuba_scenes.py" ;;
    *) usage ;;
esac

bash "$here/setup.sh"
# Dr.Jit's LLVM backend (Mitsuba's llvm_* variants) loads this library at run time.
export DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1
exec "$here/.venv/bin/python" "$script" "$@"
