#!/usr/bin/env bash
# The main job with embedded defaults: installs dependencies, builds, and counter-shades a
# scan for the Z450 (the Stanford bunny from ../shared/meshes unless a mesh is given),
# printing where the outputs went.  Usage: deploy/run.sh [MESH] [extra enhance options]
set -euo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc)" --target countershade

mesh="${1:-../shared/meshes/stanford-bunny.obj}"
[ $# -gt 0 ] && shift
if [ ! -f "$mesh" ]; then
  echo "run: no mesh at $mesh (the sample scans live in ../shared/meshes); give one: deploy/run.sh MESH" >&2
  exit 2
fi
mkdir -p out
name=$(basename "${mesh%.*}")
./build/engine/cli/countershade enhance "$mesh" -o "out/$name.wrl" --report "out/$name.report.json" "$@"
echo "outputs: $(pwd)/out/$name.wrl and $(pwd)/out/$name.report.json"
