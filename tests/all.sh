#!/usr/bin/env bash
# Every test suite of reflet, with what each needs set up first: README's test command and CI's.
#   bash tests/all.sh            all suites (Rust, then each tests/suites/*.sh: Python, browser, ...)
#   bash tests/all.sh rust       one suite by name (rust, or a file name in tests/suites/ without .sh)
# Each suite in tests/suites/ installs what it needs (a virtual environment, Chromium, OIDN) into
# target/ or a cache and exits non-zero on a failure; this script stops at the first failing suite.
set -euo pipefail
cd "$(dirname "$0")/.."
suites=("$@")
if [ ${#suites[@]} -eq 0 ]; then
  suites=(rust)
  for f in tests/suites/*.sh; do [ -e "$f" ] && suites+=("$(basename "$f" .sh)"); done
fi
for s in "${suites[@]}"; do
  start=$(date +%s)
  echo "== suite: $s"
  if [ "$s" = rust ]; then
    # Open Image Denoise for the denoiser's tests (tests/oidn.sh; where it cannot be fetched they skip and
    # say so, except in CI).
    features=()
    if oidn=$(bash tests/oidn.sh); then
      export OIDN_DIR="$oidn"
      features=(--features reflet-cli/denoise)
    elif [ -n "${CI:-}" ]; then
      echo "tests/all.sh: CI runs the denoiser's tests, and tests/oidn.sh could not fetch Open Image Denoise" >&2
      exit 1
    else
      echo "note: Open Image Denoise could not be fetched (tests/oidn.sh): the denoiser's tests skip"
    fi
    # --release: the profile of the main job (`cargo run --release -- figures`), whose dependencies and
    # library the tests then reuse (Cargo.toml says why the profile allows it).
    cargo test --release --locked "${features[@]}"
  else
    bash "tests/suites/$s.sh"
  fi
  echo "== suite $s passed in $(( $(date +%s) - start )) s"
done
echo "all suites passed: ${suites[*]}"
