#!/usr/bin/env bash
# Benchmark of countershade-server on loopback (a script, not a timed test). Prints:
#   GET /api/v1/jobs/{id} requests/s, p50 and p99 latency, idle and while a 1M-vertex job runs;
#   a 200 MB upload's throughput and the server's extra peak memory during it (from /proc).
# Targets on 2 cores: >= 20,000 req/s idle; p99 < 10 ms during a job; upload extra peak < 64 MB.
# Usage: tests/server/load.sh [BUILD_DIR]   (default build-srv; needs wrk, curl, python3)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build-srv}
server_bin="$build/server/countershade-server"
duration=${LOAD_SECONDS:-10}
connections=${LOAD_CONNECTIONS:-32}
[ -x "$server_bin" ] || { echo "no $server_bin; build the countershade-server target" >&2; exit 1; }
command -v wrk >/dev/null || { echo "wrk is missing (apt-get install wrk)" >&2; exit 1; }

work=$(mktemp -d /tmp/countershade-load.XXXXXX)
server_pid=""
cleanup() {
  if [ -n "$server_pid" ]; then kill -TERM "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

# A grid mesh as binary PLY: n x n vertices, 2 (n-1)^2 triangles.
make_grid() {
  python3 -c 'import sys; sys.path.insert(0, "tests/support"); import countershade_http as cs
cs.write_grid_ply(sys.argv[2], int(sys.argv[1]))' "$1" "$2"
}

"$server_bin" --listen 127.0.0.1:0 --data-dir "$work/data" --workers 1 >"$work/stdout" 2>"$work/server.log" &
server_pid=$!
for _ in $(seq 100); do grep -q listening "$work/stdout" 2>/dev/null && break; sleep 0.1; done
url=$(sed -n 's/.*listening on \(http[^ ]*\).*/\1/p' "$work/stdout")
echo "server $url (pid $server_pid), data dir $work/data"

rss_kb() { awk '/^VmRSS/ {print $2}' "/proc/$server_pid/status"; }

job_state() { curl -s "$url/api/v1/jobs/$1" | python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["state"], j["stage"])'; }

run_wrk() {  # label target
  wrk -t2 -c"$connections" -d"${duration}s" --latency "$2" >"$work/wrk.txt"
  local rps p50 p99
  rps=$(awk '/^Requests\/sec/ {print $2}' "$work/wrk.txt")
  p50=$(awk '$1 == "50%" {print $2}' "$work/wrk.txt")
  p99=$(awk '$1 == "99%" {print $2}' "$work/wrk.txt")
  printf '%-34s %10s req/s   p50 %8s   p99 %8s   (%s connections, %ss)\n' "$1" "$rps" "$p50" "$p99" "$connections" "$duration"
}

make_grid 20 "$work/small.ply"
small_id=$(curl -s --data-binary @"$work/small.ply" -H 'Content-Type: application/octet-stream' \
  "$url/api/v1/jobs?filename=small.ply&params=%7B%22rays%22%3A16%7D" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
for _ in $(seq 300); do [ "$(job_state "$small_id" | cut -d' ' -f1)" = succeeded ] && break; sleep 0.1; done

echo "== status requests, idle"
run_wrk "GET /api/v1/jobs/{id} idle" "$url/api/v1/jobs/$small_id"

echo "== 200 MB upload"
make_grid 2300 "$work/big.ply"
size=$(stat -c %s "$work/big.ply")
before=$(rss_kb); peak=$before
( while kill -0 "$server_pid" 2>/dev/null; do rss_kb; sleep 0.02; done ) >"$work/rss.txt" &
sampler=$!
curl -s -o "$work/upload.json" -w '%{http_code} %{time_total}\n' --data-binary @"$work/big.ply" \
  -H 'Content-Type: application/octet-stream' "$url/api/v1/jobs?filename=big.ply" >"$work/upload.txt"
kill "$sampler" 2>/dev/null || true; wait "$sampler" 2>/dev/null || true
peak=$(sort -n "$work/rss.txt" | tail -1)
read -r code seconds <"$work/upload.txt"
big_id=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1])).get("id",""))' "$work/upload.json")
[ -n "$big_id" ] && curl -s -X DELETE "$url/api/v1/jobs/$big_id" >/dev/null
python3 - "$size" "$seconds" "$before" "$peak" "$code" <<'PY'
import sys
size, seconds, before, peak, code = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
print("upload %.0f MB: HTTP %s in %.2f s = %.0f MB/s; server RSS %.1f MB before, peak %.1f MB, extra %.1f MB"
      % (size / 1e6, code, seconds, size / 1e6 / seconds, before / 1024, peak / 1024, (peak - before) / 1024))
PY

echo "== status requests while a 1M-vertex job runs"
make_grid 1000 "$work/million.ply"
million_id=$(curl -s --data-binary @"$work/million.ply" -H 'Content-Type: application/octet-stream' \
  "$url/api/v1/jobs?filename=million.ply&params=%7B%22rays%22%3A256%7D" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
for _ in $(seq 600); do
  state=$(job_state "$million_id")
  [ "$state" = "running ambient_occlusion" ] && break
  case "$state" in succeeded*|failed*) echo "job ended before the measurement: $state"; break;; esac
  sleep 0.1
done
echo "job $million_id: $(job_state "$million_id")"
run_wrk "GET /api/v1/jobs/{id} during a job" "$url/api/v1/jobs/$million_id"
echo "job $million_id after: $(job_state "$million_id")"
curl -s -X DELETE "$url/api/v1/jobs/$million_id" >/dev/null
