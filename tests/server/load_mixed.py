#!/usr/bin/env python3
"""Mixed load on loopback (a script that prints figures, not a timed test): for a fixed time,
many concurrent uploads and status polls against the real countershade-server while its
workers run the jobs, with a small job queue so that it must say 503 + Retry-After.

Prints requests served, answers by status for each kind of request, latency p50/p99 (status
polls from wrk, uploads and polls from this script), 503s and whether each carried
Retry-After, the server's RSS at start and its peak (VmHWM from /proc/PID/status), and then
waits for every accepted job and checks it succeeded with whole results that have the input's
vertex and triangle counts.

Exit 1 if an accepted job did not complete correctly, a 503 lacked Retry-After, any other
5xx or a connection error happened, or the peak RSS went over --max-rss-mb.

Usage: load_mixed.py --server BUILD/server/countershade-server [--seconds 30] [--uploaders 8]
       [--pollers 4] [--wrk-connections 16] [--queue 6] [--workers 1]
"""

import argparse
import collections
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import countershade_http as cs  # noqa: E402

# wrk reports status counts through a Lua script: one table per thread, summed in done().
WRK_LUA = r"""
local threads = {}
counts = {}
function setup(thread) table.insert(threads, thread) end
function response(status, headers, body) counts[status] = (counts[status] or 0) + 1 end
function done(summary, latency, requests)
  local total = {}
  for _, t in ipairs(threads) do
    for k, v in pairs(t:get("counts")) do total[k] = (total[k] or 0) + v end
  end
  for k, v in pairs(total) do io.write(string.format("status %d %d\n", k, v)) end
  io.write(string.format("requests %d\nerrors %d\np50_us %d\np99_us %d\n", summary.requests,
    summary.errors.connect + summary.errors.read + summary.errors.write + summary.errors.timeout,
    latency:percentile(50), latency:percentile(99)))
end
"""


def percentile(values, p):
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(p / 100.0 * (len(ordered) - 1))))]


class Tally:
    def __init__(self):
        self.lock = threading.Lock()
        self.status = collections.defaultdict(collections.Counter)  # kind -> status -> n
        self.latency = collections.defaultdict(list)  # kind -> seconds
        self.retry_after_missing = 0
        self.accepted = {}  # job id -> (vertices, triangles)

    def add(self, kind, status, seconds):
        with self.lock:
            self.status[kind][status] += 1
            self.latency[kind].append(seconds)


class Load:
    def __init__(self, args):
        self.args = args
        self.work = tempfile.mkdtemp(prefix="countershade-loadmix.")
        self.tally = Tally()
        self.stop = threading.Event()
        self.meshes = []
        for i, side in enumerate(args.grids):
            path = os.path.join(self.work, "grid%d.ply" % side)
            vertices, triangles = cs.write_grid_ply(path, side, seed=i)
            with open(path, "rb") as f:
                self.meshes.append((side, f.read(), vertices, triangles))
        config = {"queue_capacity": args.queue, "workers": args.workers, "retry_after_seconds": 1}
        config_path = os.path.join(self.work, "config.json")
        with open(config_path, "w") as f:
            json.dump(config, f)
        self.server = cs.ServerProcess(args.server, os.path.join(self.work, "data"), self.work,
                                       ["--config", config_path])

    def uploader(self, seed):
        rng = random.Random(seed)
        while not self.stop.is_set():
            # Mostly small parts; one in four a larger one, so the workers stay busy.
            side, data, vertices, triangles = self.meshes[0 if rng.random() < 0.75 else -1]
            started = time.monotonic()
            try:
                response = cs.request(self.server, "POST", cs.upload_path("grid%d.ply" % side, {"rays": 16}),
                                      body=data, headers={"Content-Type": "application/octet-stream"})
            except OSError as e:
                self.tally.add("upload", "connection error: %s" % type(e).__name__, time.monotonic() - started)
                continue
            self.tally.add("upload", response.status, time.monotonic() - started)
            if response.status == 201:
                with self.tally.lock:
                    self.tally.accepted[response.json()["id"]] = (vertices, triangles)
            elif response.status == 503:
                retry = response.headers.get("retry-after")
                if not retry or not retry.isdigit():
                    with self.tally.lock:
                        self.tally.retry_after_missing += 1
                # A polite client waits; a shorter wait keeps the queue under pressure.
                self.stop.wait(min(float(retry or 1), 0.25))

    def poller(self, seed):
        rng = random.Random(seed)
        while not self.stop.is_set():
            with self.tally.lock:
                ids = list(self.tally.accepted)
            if not ids:
                self.stop.wait(0.01)
                continue
            started = time.monotonic()
            try:
                response = cs.request(self.server, "GET", "/api/v1/jobs/" + rng.choice(ids))
                self.tally.add("poll", response.status, time.monotonic() - started)
            except OSError as e:
                self.tally.add("poll", "connection error: %s" % type(e).__name__, time.monotonic() - started)

    def rss_sampler(self, samples):
        while not self.stop.is_set():
            try:
                samples.append(self.server.status_kb("VmRSS"))
            except OSError:
                return
            self.stop.wait(0.05)

    def run_wrk(self, job_id):
        script = os.path.join(self.work, "status.lua")
        with open(script, "w") as f:
            f.write(WRK_LUA)
        result = subprocess.run(
            ["wrk", "-t2", "-c%d" % self.args.wrk_connections, "-d%ds" % self.args.seconds, "-s", script,
             "%s/api/v1/jobs/%s" % (self.server.url, job_id)], capture_output=True, text=True)
        figures, statuses = {}, collections.Counter()
        for line in result.stdout.splitlines():
            words = line.split()
            if words[:1] == ["status"]:
                statuses[int(words[1])] = int(words[2])
            elif len(words) == 2 and words[0] in ("requests", "errors", "p50_us", "p99_us"):
                figures[words[0]] = int(words[1])
        return figures, statuses

    def run(self):
        if shutil.which("wrk") is None:
            sys.exit("wrk is missing (deploy/install-deps.sh installs it)")
        self.server.start()
        start_rss = self.server.status_kb("VmRSS")
        # A job that is running for the whole measurement: the status polls' target.
        side, data, _, _ = self.meshes[-1]
        first = cs.request(self.server, "POST", cs.upload_path("first.ply", {"rays": 16}), body=data,
                           headers={"Content-Type": "application/octet-stream"})
        if first.status != 201:
            sys.exit("first upload: HTTP %d %s" % (first.status, first.body[:200]))
        first_id = first.json()["id"]
        self.tally.accepted[first_id] = self.meshes[-1][2:]
        samples = []
        threads = [threading.Thread(target=self.rss_sampler, args=(samples,), daemon=True)]
        threads += [threading.Thread(target=self.uploader, args=(i,), daemon=True) for i in range(self.args.uploaders)]
        threads += [threading.Thread(target=self.poller, args=(100 + i,), daemon=True) for i in range(self.args.pollers)]
        started = time.monotonic()
        for thread in threads:
            thread.start()
        wrk_figures, wrk_statuses = self.run_wrk(first_id)
        self.stop.set()
        for thread in threads:
            thread.join()
        elapsed = time.monotonic() - started
        peak_during_kb = self.server.status_kb("VmHWM")

        # Every accepted job must finish, correctly.
        accepted = dict(self.tally.accepted)
        docs = cs.wait_terminal(self.server, list(accepted), self.args.finish_timeout)
        wrong = []
        for job_id, (vertices, triangles) in accepted.items():
            doc = docs.get(job_id, {})
            if doc.get("state") != "succeeded":
                wrong.append("%s: %s %s" % (job_id, doc.get("state"), doc.get("error")))
                continue
            report = cs.request(self.server, "GET", "/api/v1/jobs/%s/report.json" % job_id).json()
            if (report["mesh"]["vertices"], report["mesh"]["triangles"]) != (vertices, triangles):
                wrong.append("%s: report counts %s, input %d/%d" % (job_id, report["mesh"], vertices, triangles))
                continue
            problem = cs.check_results(self.server, job_id)
            if problem:
                wrong.append("%s: %s" % (job_id, problem))
        peak_kb = self.server.status_kb("VmHWM")
        self.server.stop()
        return self.report(elapsed, wrk_figures, wrk_statuses, start_rss, peak_during_kb, peak_kb,
                           max(samples or [0]), accepted, wrong)

    def report(self, elapsed, wrk_figures, wrk_statuses, start_rss, peak_during_kb, peak_kb, sampled_kb,
               accepted, wrong):
        a = self.args
        tally = self.tally
        print("load_mixed: %d s, %d uploaders (grids %s, rays 16), %d pollers, wrk %d connections on one "
              "running job; server workers %d, queue %d" % (a.seconds, a.uploaders, "/".join(map(str, a.grids)),
                                                           a.pollers, a.wrk_connections, a.workers, a.queue))
        served = wrk_figures.get("requests", 0) + sum(sum(c.values()) for c in tally.status.values())
        print("requests served: %d (%.0f/s)" % (served, served / elapsed))
        print("  status polls (wrk):  %d  answers %s  socket errors %d  p50 %.2f ms  p99 %.2f ms" % (
            wrk_figures.get("requests", 0), dict(sorted(wrk_statuses.items())), wrk_figures.get("errors", 0),
            wrk_figures.get("p50_us", 0) / 1000, wrk_figures.get("p99_us", 0) / 1000))
        for kind in ("poll", "upload"):
            latency = tally.latency[kind]
            print("  %-19s %d  answers %s  p50 %.1f ms  p99 %.1f ms" % (
                "status polls (py):" if kind == "poll" else "uploads:", len(latency),
                dict(sorted(tally.status[kind].items(), key=str)), percentile(latency, 50) * 1000,
                percentile(latency, 99) * 1000))
        busy = tally.status["upload"][503]
        print("queue full: %d answers 503, %d without a valid Retry-After" % (busy, tally.retry_after_missing))
        print("server RSS: %.1f MB at start, %.1f MB sampled max, peak (VmHWM) %.1f MB during the load, "
              "%.1f MB after downloading every result" % (start_rss / 1024, sampled_kb / 1024,
                                                          peak_during_kb / 1024, peak_kb / 1024))
        print("jobs: %d accepted, %d completed correctly, %d not" % (len(accepted), len(accepted) - len(wrong), len(wrong)))
        for line in wrong:
            print("WRONG: " + line)
        bad_statuses = [(kind, s, n) for kind, c in tally.status.items() for s, n in c.items()
                        if not (isinstance(s, int) and (s < 500 or s == 503))]
        bad_statuses += [("wrk", s, n) for s, n in wrk_statuses.items() if s >= 500]
        for kind, status, n in bad_statuses:
            print("ERROR: %s answered %s %d times" % (kind, status, n))
        over = peak_kb / 1024 > a.max_rss_mb
        if over:
            print("ERROR: peak RSS %.1f MB over the bound %d MB" % (peak_kb / 1024, a.max_rss_mb))
        ok = not (wrong or bad_statuses or over or tally.retry_after_missing or wrk_figures.get("errors", 0))
        if ok:
            shutil.rmtree(self.work, ignore_errors=True)
        else:
            print("work dir kept: " + self.work)
        return 0 if ok else 1


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--server", required=True)
    parser.add_argument("--seconds", type=int, default=30)
    parser.add_argument("--uploaders", type=int, default=8)
    parser.add_argument("--pollers", type=int, default=4)
    parser.add_argument("--wrk-connections", type=int, default=16)
    parser.add_argument("--queue", type=int, default=6, help="server queue_capacity")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--grids", type=int, nargs=2, default=[30, 200], help="small and large grid sides")
    parser.add_argument("--max-rss-mb", type=int, default=1024)
    parser.add_argument("--finish-timeout", type=float, default=600)
    args = parser.parse_args()
    sys.exit(Load(args).run())


if __name__ == "__main__":
    main()
