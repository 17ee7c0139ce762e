#!/bin/sh
# Runs the browser tests: copies the test files into the build dir (node_modules stays out of
# the source tree), installs playwright-core from package-lock.json with `npm ci` (no browser
# download: the tests drive Debian's /usr/bin/chromium), then runs them. Exit 77 = skipped.
# Usage: run.sh SOURCE_DIR WORK_DIR
set -eu
source_dir=$1
work_dir=$2
if [ ! -x /usr/bin/chromium ]; then
  echo "SKIPPED: /usr/bin/chromium is not installed (deploy/install-deps.sh installs it)"
  exit 77
fi
if ! command -v npm >/dev/null || ! command -v node >/dev/null; then
  echo "SKIPPED: node and npm are not installed (deploy/install-deps.sh installs them)"
  exit 77
fi
mkdir -p "$work_dir"
cp "$source_dir/package.json" "$source_dir/package-lock.json" "$source_dir"/*.test.mjs "$work_dir/"
cd "$work_dir"
npm ci --no-audit --no-fund --prefer-offline --loglevel=error
exec node --test --test-concurrency=1 --test-reporter=spec ./*.test.mjs
