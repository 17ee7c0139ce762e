#!/usr/bin/env bash
# The issue-11 benchmark matrix: the sample bunny, the relief tablet and Suzanne (make_meshes.py),
# at 30, 50 and 100 mm, renderer radius 0.5, 1 and 2 mm, light from above and a uniform sky,
# the engine's default (one colour for both lights) and colours made for the light of the
# render ("matched"), against the plain print. Appends one JSON line per case and band to
# $RESULTS ($WORK/results.jsonl) and prints the tables; tests/fidelity/summarise.py checks the criteria.
# Needs Blender (deploy/install-deps.sh --fidelity) and a build (build/cli/countershade).
# About 1.5 hours on 2 cores; renders are cached in $WORK, so a rerun continues.
set -euo pipefail
cd "$(dirname "$0")/../.."
WORK=${WORK:-/tmp/countershade-fidelity}
SHARED=${SHARED:-../shared}
MESHES=${MESHES:-bunny suzanne relief}
mkdir -p "$WORK"
[ -f "$WORK/meshes/relief.ply" ] ||
  blender -b --factory-startup -P tests/fidelity/make_meshes.py -- "$WORK/meshes" >/dev/null
for mesh in $MESHES; do
  case $mesh in
    bunny) path=$SHARED/meshes/stanford-bunny.obj orient=y-up ;;
    *) path=$WORK/meshes/$mesh.ply orient=keep ;;
  esac
  [ -f "$path" ] || { echo "missing $path (the sample bunny lives in ../shared/meshes)"; exit 1; }
  /usr/bin/python3 tests/fidelity/run_cases.py --mesh "$path" --name "$mesh" --orient "$orient" \
    --sizes "${SIZES:-30,50,100}" --radii "${RADII:-0.5,1,2}" --lights "${LIGHTS:-top,uniform}" \
    --variants "${VARIANTS:-default;matched=--lighting {light}}" --work "$WORK" --json "${RESULTS:-$WORK/results.jsonl}"
done
