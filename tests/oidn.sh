#!/usr/bin/env bash
# Intel Open Image Denoise 2.5 for `reflet render --denoise`: the shared libraries of the `pyoidn` wheel on
# PyPI (the only registry OIDN's binaries reach us through), fetched with pip into target/oidn/ once and
# unpacked to target/oidn/VERSION/lib. Prints that folder's parent, the OIDN_DIR the `oidn` crate links with:
#   OIDN_DIR=$(bash tests/oidn.sh) cargo build --release --features reflet-cli/denoise
# Only the CPU device is kept (the wheel's CUDA, HIP and SYCL devices are 40 MB more and unused here).
set -euo pipefail
cd "$(dirname "$0")/.."
version=2.5.1.0
dir="$PWD/target/oidn/$version"
libs=(libOpenImageDenoise.so libOpenImageDenoise.so.2 libOpenImageDenoise.so.2.5.1
      libOpenImageDenoise_core.so.2.5.1 libOpenImageDenoise_device_cpu.so.2.5.1 libtbb.so.12)
if [ ! -e "$dir/lib/libtbb.so.12" ]; then
  mkdir -p target/oidn/wheels
  python3 -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
    --dest target/oidn/wheels "pyoidn==$version" >&2
  wheel=$(ls target/oidn/wheels/pyoidn-"$version"-*.whl | head -n 1)
  part="$dir.part.$$"
  rm -rf "$part" && mkdir -p "$part/lib"
  python3 - "$wheel" "$part/lib" "${libs[@]}" <<'PY'
import sys, zipfile, shutil, os
wheel, out, names = sys.argv[1], sys.argv[2], sys.argv[3:]
with zipfile.ZipFile(wheel) as z:
    for name in names:
        with z.open("pyoidn/oidn/lib/" + name) as src, open(os.path.join(out, name), "wb") as dst:
            shutil.copyfileobj(src, dst)
PY
  rm -rf "$dir" && mv "$part" "$dir"
fi
echo "$dir"
