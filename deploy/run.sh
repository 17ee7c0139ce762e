#!/usr/bin/env bash
# The main job with embedded defaults: installs dependencies, builds, and starts the job
# service on http://127.0.0.1:8080 with its data (SQLite job store, uploads, results) in
# ./var. No other server is needed. Ctrl-C stops it gracefully; accepted jobs are kept.
#   deploy/run.sh [countershade-server options, e.g. --listen 127.0.0.1:9090 --workers 2]
# The command line alone: build/cli/countershade enhance MESH -o OUT.wrl
set -euo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc)" --target countershade-server countershade
mkdir -p var
echo "run: data in $(pwd)/var; try: curl -F file=@../shared/meshes/stanford-bunny.obj http://127.0.0.1:8080/api/v1/jobs"
exec ./build/server/countershade-server --listen 127.0.0.1:8080 --data-dir ./var "$@"
