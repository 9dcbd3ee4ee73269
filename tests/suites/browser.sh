#!/usr/bin/env bash
# Browser tests of `reflet serve` (tests/browser/): Debian's Chromium, headless, driven by playwright-core
# from npm (Playwright's own browser download is not used). Installs what is missing, builds reflet in
# release, runs the tests with node's test runner.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ ! -x /usr/bin/chromium ]; then
  echo "installing Debian's chromium"
  if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq chromium >/dev/null
fi
(cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)
cargo build --locked --release -p reflet-cli
cd tests/browser
node --test --test-concurrency=1 serve.test.mjs
