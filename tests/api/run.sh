#!/bin/sh
# Lints api/openapi.yaml with Redocly's OpenAPI linter (@redocly/cli from npm, pinned in
# package-lock.json and installed with `npm ci` into the build dir, as tests/web does), with the
# rules of redocly.yaml. Any error fails, warnings too: the document stays clean.
# Exit 77 = skipped. Usage: run.sh SOURCE_DIR WORK_DIR OPENAPI_FILE
set -eu
source_dir=$1
work_dir=$2
document=$3
if ! command -v npm >/dev/null || ! command -v node >/dev/null; then
  echo "SKIPPED: node and npm are not installed (deploy/install-deps.sh installs them)"
  exit 77
fi
mkdir -p "$work_dir"
cp "$source_dir/package.json" "$source_dir/package-lock.json" "$source_dir/redocly.yaml" "$work_dir/"
cd "$work_dir"
npm ci --no-audit --no-fund --prefer-offline --loglevel=error
REDOCLY_TELEMETRY=off REDOCLY_SUPPRESS_UPDATE_NOTICE=true \
  ./node_modules/.bin/redocly lint --config redocly.yaml --format=stylish "$document" > lint.txt 2>&1 ||
  { cat lint.txt; exit 1; }
cat lint.txt
if grep -Eq "^ +[0-9]+:[0-9]+ +warning" lint.txt; then
  echo "FAILED: the linter warns"
  exit 1
fi
