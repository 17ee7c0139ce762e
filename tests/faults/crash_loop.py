#!/usr/bin/env python3
"""Crash loop: kill -9 the real countershade-server at chosen moments of a job's life, restart
it, and check that nothing answered 201 is lost, no result is half a file, and no print reaches
the hot folder twice.

Each round starts the server (loopback, one data dir for the whole loop, a hot-folder printer
when the server knows --printer), checks every job it has answered 201 so far, submits small
jobs, then aims a kill -9 at one moment of the lifecycle:

  upload    the body of a large upload is on its way (a fraction sent, the rest pending)
  ao        a large job reports stage ambient_occlusion
  write     a result temporary (.result.*.tmp-*) has appeared in the job's folder
  handoff   the spooler's hidden temporary has appeared in the hot folder
  random    a random time up to 2 s while uploads, jobs and prints are all in flight

A moment that is not seen within its time limit falls back to a random kill and is counted as
missed. After the last kill the server is started once more and everything must finish:

  lost     a job answered 201 that ends failed/canceled/unknown, or has no valid results
  doubled  a job whose print file reached the consumer more than once
  missing  a print-requested job whose print never arrived
  leftover temporaries (AtomicFile's .tmp-, upload .part) in the data dir or hot folder

A consumer thread plays the printer's watcher: it moves every visible file in the hot folder to
processed/ under a unique name and counts deliveries by job id.

Usage: crash_loop.py --server BUILD/server/countershade-server [--kills N] [--seed S]
Exit 0 when lost = doubled = missing = bad results = leftovers = 0, else 1.
"""

import argparse
import collections
import os
import random
import shutil
import sys
import tempfile
import threading
import time
import urllib.parse

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import countershade_http as cs  # noqa: E402

PHASES = ("upload", "ao", "write", "handoff", "random")
PRINTER = "crash-hot"


class HotFolderConsumer(threading.Thread):
    """Takes visible files out of the hot folder (as a printer's watcher would) into
    processed/, never overwriting, and counts print files by the job id in their name."""

    def __init__(self, folder):
        super().__init__(daemon=True)
        self.folder = folder
        self.processed = os.path.join(folder, "processed")
        os.makedirs(self.processed, exist_ok=True)
        self.deliveries = collections.Counter()
        self.lock = threading.Lock()
        self.stopping = threading.Event()
        self.taken = 0

    def run(self):
        while not self.stopping.is_set():
            self.take_once()
            time.sleep(0.02)

    def take_once(self):
        for name in sorted(os.listdir(self.folder)):
            path = os.path.join(self.folder, name)
            if name.startswith(".") or name.endswith(".failed") or not os.path.isfile(path):
                continue
            self.taken += 1
            try:
                os.rename(path, os.path.join(self.processed, "%s.%d" % (name, self.taken)))
            except FileNotFoundError:
                continue  # withdrawn by the spooler between listdir and rename
            if name.endswith(".wrl"):
                with self.lock:
                    self.deliveries[name.split(".")[0]] += 1

    def counts(self):
        with self.lock:
            return dict(self.deliveries)


class SlowUpload(threading.Thread):
    """A raw POST that sends its body in small pieces, so a kill lands mid-body."""

    def __init__(self, server, data, piece=64 * 1024, pause_s=0.004):
        super().__init__(daemon=True)
        self.server, self.data, self.piece, self.pause_s = server, data, piece, pause_s
        self.sent = 0
        self.status = None
        self.body = b""
        self.error = None

    def run(self):
        import http.client

        connection = http.client.HTTPConnection(self.server.host, self.server.port, timeout=60)
        try:
            connection.putrequest("POST", cs.upload_path("slow.ply", {"rays": 16}))
            connection.putheader("Content-Type", "application/octet-stream")
            connection.putheader("Content-Length", str(len(self.data)))
            connection.endheaders()
            for start in range(0, len(self.data), self.piece):
                connection.send(self.data[start:start + self.piece])
                self.sent = start + self.piece
                time.sleep(self.pause_s)
            response = connection.getresponse()
            self.status, self.body = response.status, response.read()
        except (OSError, Exception) as e:  # the kill cuts the connection
            self.error = e
        finally:
            connection.close()


class CrashLoop:
    def __init__(self, args):
        self.args = args
        self.rng = random.Random(args.seed)
        self.work = args.work or tempfile.mkdtemp(prefix="countershade-crash.")
        self.data_dir = os.path.join(self.work, "data")
        self.hot = os.path.join(self.work, "hot")
        os.makedirs(self.hot, exist_ok=True)
        self.consumer = HotFolderConsumer(self.hot)
        self.ledger = {}  # job id -> {"print": bool, "large": bool}
        self.checked = set()  # succeeded jobs whose results were downloaded and checked
        self.problems = []
        self.kills = collections.Counter()
        self.hits = collections.Counter()
        self.unanswered = 0
        self.small = os.path.join(self.work, "small.ply")
        self.large = os.path.join(self.work, "large.ply")
        cs.write_grid_ply(self.small, args.small_grid, seed=1)
        cs.write_grid_ply(self.large, args.large_grid, seed=2)
        with open(self.large, "rb") as f:
            self.large_bytes = f.read()
        self.printing = False
        self.server = None

    # -- server ---------------------------------------------------------------------------

    def new_server(self, with_printer):
        extra = ["--printer", "%s=hotfolder:%s" % (PRINTER, self.hot)] if with_printer else []
        return cs.ServerProcess(self.args.server, self.data_dir, self.work, extra)

    def start_server(self):
        if self.server is None:
            # Does this server know --printer? (The flag came with the spooler's routes.)
            try:
                self.server = self.new_server(True).start()
                self.printing = self.print_param_accepted()
            except RuntimeError:
                self.server = self.new_server(False).start()
                self.printing = False
            if not self.printing:
                print("crash loop: this server has no --printer/print param; hand-off kills "
                      "fall back to random moments", flush=True)
        else:
            self.server = self.new_server(self.printing).start()

    def print_param_accepted(self):
        response = cs.upload(self.server, self.small, "probe.ply", self.params(small=True, printing=True))
        if response.status == 201:
            self.ledger[response.json()["id"]] = {"print": True, "large": False}
            return True
        return False

    def params(self, small, printing):
        params = {"rays": 16 if small else self.args.large_rays}
        if printing:
            params["print"] = {"printer": PRINTER}
        return params

    # -- jobs -----------------------------------------------------------------------------

    def submit(self, large):
        printing = self.printing and self.rng.random() < 0.5
        path = self.large if large else self.small
        try:
            response = cs.upload(self.server, path, "large.ply" if large else "small.ply",
                                 self.params(not large, printing))
        except OSError:
            self.unanswered += 1
            return None
        if response.status == 201:
            job_id = response.json()["id"]
            self.ledger[job_id] = {"print": printing, "large": large}
            return job_id
        if response.status != 503:
            self.problems.append("upload answered %d: %s" % (response.status, response.body[:200]))
        return None

    def check_after_restart(self):
        """Every job answered 201 is still alive or has succeeded with whole results."""
        for job_id in list(self.ledger):
            try:
                doc = cs.job(self.server, job_id)
            except RuntimeError as e:
                self.problems.append("lost: %s" % e)
                self.ledger.pop(job_id)
                continue
            if doc["state"] in ("failed", "canceled"):
                self.problems.append("lost: job %s ended %s: %s" % (job_id, doc["state"], doc.get("error")))
                self.ledger.pop(job_id)
            elif doc["state"] == "succeeded" and job_id not in self.checked:
                self.checked.add(job_id)
                problem = cs.check_results(self.server, job_id)
                if problem:
                    self.problems.append("bad result of %s: %s" % (job_id, problem))
            elif doc["state"] != "succeeded":
                # Not finished: no result may be served, not even part of one.
                for name in ("result.wrl", "result.ply"):
                    response = cs.request(self.server, "GET", "/api/v1/jobs/%s/%s" % (job_id, name))
                    if response.status != 409:
                        self.problems.append("%s of unfinished job %s: HTTP %d" % (name, job_id, response.status))

    # -- aimed kills ----------------------------------------------------------------------

    def wait_for(self, condition, timeout_s, pause_s=0.0005):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if condition():
                return True
            if not self.server.alive():
                return False
            time.sleep(pause_s)
        return False

    def aim_upload(self):
        upload = SlowUpload(self.server, self.large_bytes)
        upload.start()
        fraction = self.rng.uniform(0.1, 0.9)
        hit = self.wait_for(lambda: upload.sent >= fraction * len(self.large_bytes), 20, 0.001)
        self.server.kill9()
        upload.join()
        if upload.status == 201:  # finished before the kill after all
            self.ledger[cs.Response(201, {}, upload.body).json()["id"]] = {"print": False, "large": True}
        else:
            self.unanswered += 1
        return hit

    def stage_of(self, job_id):
        try:
            doc = cs.job(self.server, job_id, timeout_s=2)
            return doc["state"], doc.get("stage")
        except (OSError, RuntimeError):
            return None, None

    def aim_ao(self):
        job_id = self.submit(large=True)
        if not job_id:
            return False
        hit = self.wait_for(lambda: self.stage_of(job_id)[1] == "ambient_occlusion", 60, 0.01)
        if hit:
            time.sleep(self.rng.uniform(0, 0.3))
        self.server.kill9()
        return hit

    def aim_write(self):
        job_id = self.submit(large=True)
        if not job_id:
            return False
        job_dir = os.path.join(self.data_dir, "jobs", job_id)

        def temporary_seen():
            try:
                return any(".tmp-" in name for name in os.listdir(job_dir))
            except FileNotFoundError:
                return False

        hit = self.wait_for(temporary_seen, 90)
        if hit and self.rng.random() < 0.5:
            # While the result is being written it must not be served.
            response = cs.request(self.server, "GET", "/api/v1/jobs/%s/result.wrl" % job_id)
            if response.status != 409:
                self.problems.append("result.wrl during the write: HTTP %d" % response.status)
        self.server.kill9()
        return hit

    def aim_handoff(self):
        if not self.printing:
            return self.aim_random()
        jobs = [self.submit_printed() for _ in range(2)]
        if not any(jobs):
            return False

        def hidden_seen():
            return any(name.startswith(".") for name in os.listdir(self.hot))

        hit = self.wait_for(hidden_seen, 30)
        if hit:
            time.sleep(self.rng.choice((0, 0, 0.0005, 0.002)))
        self.server.kill9()
        return hit

    def submit_printed(self):
        try:
            response = cs.upload(self.server, self.small, "print.ply", self.params(True, True))
        except OSError:
            self.unanswered += 1
            return None
        if response.status != 201:
            return None
        job_id = response.json()["id"]
        self.ledger[job_id] = {"print": True, "large": False}
        return job_id

    def aim_random(self):
        upload = SlowUpload(self.server, self.large_bytes, pause_s=0.01)
        upload.start()
        self.submit(large=True)
        time.sleep(self.rng.uniform(0, 2.0))
        self.server.kill9()
        upload.join()
        if upload.status == 201:
            self.ledger[cs.Response(201, {}, upload.body).json()["id"]] = {"print": False, "large": True}
        elif upload.status is None:
            self.unanswered += 1
        return True

    # -- the loop -------------------------------------------------------------------------

    def run(self):
        self.consumer.start()
        started = time.monotonic()
        for round_number in range(self.args.kills):
            phase = PHASES[round_number % len(PHASES)]
            self.start_server()
            self.check_after_restart()
            for _ in range(self.rng.randint(1, 2)):
                self.submit(large=False)
            hit = getattr(self, "aim_" + phase)()
            self.kills[phase] += 1
            self.hits[phase] += int(hit)
            print("kill %d/%d at %-8s %s  (jobs %d, %.0f s)" % (
                round_number + 1, self.args.kills, phase, "hit" if hit else "missed",
                len(self.ledger), time.monotonic() - started), flush=True)
        return self.finish(started)

    def finish(self, started):
        self.start_server()
        self.check_after_restart()
        docs = cs.wait_terminal(self.server, list(self.ledger), self.args.finish_timeout)
        succeeded = 0
        for job_id, doc in docs.items():
            if doc["state"] != "succeeded":
                self.problems.append("lost: job %s is %s at the end: %s" % (job_id, doc["state"], doc.get("error")))
                continue
            succeeded += 1
            if job_id not in self.checked:
                self.checked.add(job_id)
                problem = cs.check_results(self.server, job_id)
                if problem:
                    self.problems.append("bad result of %s: %s" % (job_id, problem))
        printed = sorted(j for j, info in self.ledger.items() if info["print"])
        deliveries = {}
        if self.printing:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                deliveries = self.consumer.counts()
                if all(deliveries.get(j, 0) >= 1 for j in printed):
                    break
                time.sleep(0.1)
            time.sleep(1.0)  # a late duplicate would arrive now
            deliveries = self.consumer.counts()
        orphans = self.unreported_jobs()
        for job_id, doc in cs.wait_terminal(self.server, orphans, self.args.finish_timeout).items():
            if doc["state"] != "succeeded":
                self.problems.append("job %s (no client heard of it) is %s" % (job_id, doc["state"]))
        self.server.stop()
        self.consumer.stopping.set()
        self.consumer.join()

        doubled = sorted(j for j, n in deliveries.items() if n > 1)
        missing = [j for j in printed if deliveries.get(j, 0) == 0] if self.printing else []
        strays = sorted(set(deliveries) - set(printed) - set(orphans))
        leftovers = cs.leftover_temporaries(self.data_dir) + [
            os.path.join(self.hot, n) for n in os.listdir(self.hot) if n.startswith(".")]
        lost = [p for p in self.problems if p.startswith("lost")]
        bad = [p for p in self.problems if not p.startswith("lost")]
        for problem in self.problems:
            print("PROBLEM: " + problem)
        for job_id in doubled:
            print("DOUBLED: job %s delivered %d times" % (job_id, deliveries[job_id]))
        for job_id in missing:
            print("MISSING PRINT: job %s" % job_id)
        for path in leftovers:
            print("LEFTOVER: " + path)
        for job_id in strays:
            print("STRAY PRINT: job %s was never asked to print" % job_id)
        phases = ", ".join("%s %d/%d" % (p, self.hits[p], self.kills[p]) for p in PHASES if self.kills[p])
        print("crash loop: kills %d (moments hit: %s), jobs %d answered 201, succeeded %d, "
              "unanswered uploads %d, jobs no client heard of %d, prints %d delivered %d, "
              "lost %d, doubled %d, missing prints %d, bad results %d, leftovers %d, %.0f s"
              % (sum(self.kills.values()), phases, len(self.ledger) + len(lost), succeeded,
                 self.unanswered, len(orphans), len(printed), sum(deliveries.values()), len(lost),
                 len(doubled), len(missing), len(bad), len(leftovers), time.monotonic() - started))
        ok = not (self.problems or doubled or missing or leftovers or strays)
        if ok and not self.args.keep:
            shutil.rmtree(self.work, ignore_errors=True)
        else:
            print("work dir kept: " + self.work)
        return 0 if ok else 1

    def unreported_jobs(self):
        """Jobs the server holds that no client got a 201 for (killed between commit and
        answer): allowed, but they must also finish and are reported."""
        ids, cursor = [], None
        while True:
            path = "/api/v1/jobs?limit=200" + ("&cursor=" + urllib.parse.quote(cursor) if cursor else "")
            page = cs.request(self.server, "GET", path).json()
            ids += [j["id"] for j in page["jobs"]]
            cursor = page.get("next_cursor")
            if not cursor:
                break
        return [j for j in ids if j not in self.ledger]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--server", required=True, help="countershade-server binary")
    parser.add_argument("--kills", type=int, default=int(os.environ.get("CRASH_KILLS", 8)))
    parser.add_argument("--seed", type=int, default=int(os.environ.get("CRASH_SEED", 1)))
    parser.add_argument("--small-grid", type=int, default=30, help="side of the small grid meshes")
    parser.add_argument("--large-grid", type=int, default=300, help="side of the large grid meshes")
    parser.add_argument("--large-rays", type=int, default=64)
    parser.add_argument("--finish-timeout", type=float, default=300)
    parser.add_argument("--work", help="work dir (default: a new temp dir, removed on success)")
    parser.add_argument("--keep", action="store_true", help="keep the work dir on success")
    args = parser.parse_args()
    if not os.access(args.server, os.X_OK):
        sys.exit("no executable %s" % args.server)
    sys.exit(CrashLoop(args).run())


if __name__ == "__main__":
    main()
