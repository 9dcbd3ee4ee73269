#!/usr/bin/env bash
# Every test suite of reflet, with what each needs set up first: README's test command and CI's.
#   bash tests/all.sh            all suites (Rust, then each tests/suites/*.sh: Python, browser, ...)
#   bash tests/all.sh rust       one suite by name (rust, or a file name in tests/suites/ without .sh)
# Each suite in tests/suites/ installs what it needs (a virtual environment, Chromium, OIDN) into
# target/ or a cache and exits non-zero on a failure; this script stops at the first failing suite.
#
# Time (docs/benchmarks.md, "Test suite time"): the suites' downloads and installs (`SUITE.sh --setup`:
# pip, apt, npm; network and disk, little CPU) run in the background while the Rust suite compiles, and
# every suite uses the one release build of the CLI that the Rust suite made (same features, so Cargo
# builds nothing again).
set -euo pipefail
cd "$(dirname "$0")/.."
suites=("$@")
if [ ${#suites[@]} -eq 0 ]; then
  suites=(rust)
  for f in tests/suites/*.sh; do [ -e "$f" ] && suites+=("$(basename "$f" .sh)"); done
fi

# Open Image Denoise for the denoiser's tests (tests/oidn.sh; where it cannot be fetched they skip and say
# so, except in CI). The other suites build the CLI with the same features, to reuse the Rust suite's build.
export REFLET_CLI_FEATURES=""
if oidn=$(bash tests/oidn.sh); then
  export OIDN_DIR="$oidn"
  REFLET_CLI_FEATURES="reflet-cli/denoise"
elif [ -n "${CI:-}" ]; then
  echo "tests/all.sh: CI runs the denoiser's tests, and tests/oidn.sh could not fetch Open Image Denoise" >&2
  exit 1
else
  echo "note: Open Image Denoise could not be fetched (tests/oidn.sh): the denoiser's tests skip"
fi

# The other suites' setups, started now, each logged; a suite waits for its own before it runs.
declare -A setup_pid
logs=target/test-setup
mkdir -p "$logs"
if [ ${#suites[@]} -gt 1 ]; then
  for s in "${suites[@]}"; do
    if [ "$s" != rust ] && grep -q -- '--setup' "tests/suites/$s.sh"; then
      bash "tests/suites/$s.sh" --setup >"$logs/$s.log" 2>&1 &
      setup_pid[$s]=$!
    fi
  done
fi

for s in "${suites[@]}"; do
  start=$(date +%s)
  echo "== suite: $s"
  if [ "$s" = rust ]; then
    features=()
    [ -n "$REFLET_CLI_FEATURES" ] && features=(--features "$REFLET_CLI_FEATURES")
    # --release: the profile of the main job (`cargo run --release -- figures`), whose dependencies and
    # library the tests then reuse (Cargo.toml says why the profile allows it).
    cargo test --release --locked "${features[@]}"
  else
    if [ -n "${setup_pid[$s]:-}" ]; then
      if ! wait "${setup_pid[$s]}"; then
        cat "$logs/$s.log" >&2
        echo "tests/all.sh: the $s suite's setup failed (its log is above, and in $logs/$s.log)" >&2
        exit 1
      fi
      cat "$logs/$s.log"
    fi
    bash "tests/suites/$s.sh"
  fi
  echo "== suite $s passed in $(( $(date +%s) - start )) s"
done
echo "all suites passed: ${suites[*]}"
