#!/usr/bin/env bash
# Set up the environment for the peer benchmarks (bench/peers/).
#
# - installs Debian's libLLVM 19 if missing (Dr.Jit's LLVM backend loads it at run time);
# - creates the virtual environment bench/peers/.venv with mitsuba, numpy and embreex (Embree 4).
#
# Idempotent: a second run only checks that everything is already there.
# Use it as `bash bench/peers/setup.sh`; run.sh calls it for you.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
libllvm=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1

# Python packages, pinned so a rerun measures the same peer.
python_packages=(mitsuba==3.9.1 drjit==1.5.0 numpy embreex)

if [[ ! -e "$libllvm" ]]; then
    echo "setup: installing libllvm19 (for Mitsuba's llvm_ad_rgb variant)" >&2
    if ! apt-get install -y --no-install-recommends libllvm19 >/dev/null 2>&1; then
        apt-get update >/dev/null
        apt-get install -y --no-install-recommends libllvm19 >/dev/null
    fi
fi

if [[ ! -x "$venv/bin/python" ]]; then
    echo "setup: creating $venv" >&2
    python3 -m venv "$venv"
fi

# A stamp records what was installed, so a rerun skips pip entirely.
stamp="$venv/.installed"
wanted="${python_packages[*]}"
if [[ ! -f "$stamp" || "$(cat "$stamp")" != "$wanted" ]]; then
    echo "setup: pip installing ${wanted}" >&2
    "$venv/bin/python" -m pip install --quiet --upgrade pip
    "$venv/bin/python" -m pip install --quiet "${python_packages[@]}"
    echo "$wanted" > "$stamp"
fi
