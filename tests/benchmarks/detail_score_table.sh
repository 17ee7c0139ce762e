#!/usr/bin/env bash
# The detail score (plain -> enhanced) of a mesh at several print heights, for each counter-
# shading amplitude, through the CLI's report (the predicted score, validated by tests/fidelity).
# Prints one table row per height and mode.
#   tests/benchmarks/detail_score_table.sh BUILD_DIR [MESH] [RAYS] [HEIGHTS...]
# Default: the bunny from ../shared/meshes, 256 rays, 30 50 100 mm.
set -euo pipefail
build=${1:?usage: $0 BUILD_DIR [MESH] [RAYS] [HEIGHTS...]}
here=$(cd "$(dirname "$0")/../.." && pwd)
mesh=${2:-$here/../shared/meshes/stanford-bunny.obj}
rays=${3:-256}
shift $(( $# > 3 ? 3 : $# ))
heights=("$@")
[ ${#heights[@]} -gt 0 ] || heights=(30 50 100)
cli=$build/cli/countershade
[ -x "$cli" ] || { echo "no $cli: build the countershade target first" >&2; exit 2; }
[ -f "$mesh" ] || { echo "no mesh $mesh" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

printf '%-9s %-11s %6s %9s %9s %9s %9s\n' height_mm amplitude rays plain enhanced clamped normaliser
for h in "${heights[@]}"; do
  for amplitude in optimised balanced percentile; do
    "$cli" enhance "$mesh" -o "$work/out.wrl" --height-mm "$h" --rays "$rays" \
      --amplitude "$amplitude" --report "$work/report.json" --quiet
    python3 - "$work/report.json" "$h" "$amplitude" "$rays" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
s, sh = r["detail_score"], r["shading"]
print(f"{sys.argv[2]:<9} {sys.argv[3]:<11} {sys.argv[4]:>6} {s['plain']:9.3f} {s['enhanced']:9.3f} "
      f"{sh['clamped_vertices']:9d} {sh['normaliser']:9.4f}")
PY
  done
done
