#!/usr/bin/env bash
# Browser tests of `reflet serve` (tests/browser/): Debian's Chromium, headless, driven by playwright-core
# from npm (Playwright's own browser download is not used). Installs what is missing, builds reflet in
# release, runs the tests with node's test runner.
#   bash tests/suites/browser.sh            set up, then test (tests/all.sh runs it)
#   bash tests/suites/browser.sh --setup    only Chromium, Node.js and playwright-core (tests/all.sh runs
#                                           this in the background while the Rust suite compiles)
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
apt_install() {
  echo "installing from Debian's packages: $*"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >/dev/null
}
[ -x /usr/bin/chromium ] || apt_install chromium
command -v npm >/dev/null || apt_install nodejs npm
# playwright-core 1.66 needs Node.js 20 or later (the machines' own Node.js; Debian 12's is 18).
node -e 'process.exit(Number(process.versions.node.split(".")[0]) >= 20 ? 0 : 1)' || {
  echo "browser tests: Node.js $(node --version) is too old; playwright-core needs Node.js 20 or later" >&2
  exit 1
}
(cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)
[ "${1:-}" = --setup ] && exit 0
# The CLI with the features the Rust suite built it with (tests/all.sh exports them), so it is not rebuilt.
cargo build --locked --release -p reflet-cli ${REFLET_CLI_FEATURES:+--features "$REFLET_CLI_FEATURES"}
cd tests/browser
node --test --test-concurrency=1 serve.test.mjs
