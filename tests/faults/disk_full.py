#!/usr/bin/env python3
"""Disk full, over real HTTP against the real countershade-server.

The data dir (and, where the server has printers, the hot folder) sits on a small tmpfs that
this script mounts (root only; without it the script exits 77, which ctest reports as skipped).
Free space is set exactly with a filler file. Each case expects a clear error naming the OS
error, a server that stays up and answers the next request once space is back, and nothing
partial left behind (no AtomicFile temporaries, no upload parts, no job folder for a refused
upload, no result served for a failed job):

  upload    the body does not fit: 507 with "No space left on device"; no job is created
  result    the upload fits, the results do not (the PLY, or only the VRML written after it):
            the job fails with io_error and the message, and keeps no result file
  full      not one free page: the upload is refused, and the job store (SQLite, same disk)
            keeps answering reads
  store     room for the upload but little or none for the store's commit, in steps of a
            page: each upload is 201 or refused with 503/507 and a reason, the server stays
            up, every job answered 201 ends once space is back (a state change the store
            could not commit is retried, not dropped), and after a restart with space back every job answered 201 is there (whether
            SQLite itself ran out, SQLITE_FULL answered 507, is printed: its WAL may reuse
            pages it has)
  back      space is freed: the next upload succeeds with whole results
  hotfolder the hot folder is full: the print fails with the OS error, nothing hidden is left
            in the folder, and a resend after space is back delivers it once

Usage: disk_full.py --server BUILD/server/countershade-server
"""

import argparse
import errno
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import countershade_http as cs  # noqa: E402

SKIP = 77
PRINTER = "full-hot"
ENOSPC_TEXT = os.strerror(errno.ENOSPC)  # "No space left on device"


def mount_tmpfs(where, size):
    os.makedirs(where, exist_ok=True)
    result = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=%s" % size, "tmpfs", where],
                            capture_output=True, text=True)
    return result.returncode == 0, result.stderr.strip()


def unmount(where):
    subprocess.run(["umount", "-l", where], capture_output=True)


def free_bytes(path):
    stat = os.statvfs(path)
    return stat.f_bavail * stat.f_frsize


class Filler:
    """Takes the free space of a file system down to a chosen amount with one file."""

    def __init__(self, directory):
        self.path = os.path.join(directory, "filler")

    def leave(self, free_target):
        self.release()
        with open(self.path, "wb") as f:
            chunk = b"\0" * (1 << 20)
            while True:
                room = free_bytes(os.path.dirname(self.path)) - free_target
                if room <= 0:
                    break
                try:
                    f.write(chunk[:min(len(chunk), room)])
                    f.flush()
                except OSError as e:
                    if e.errno != errno.ENOSPC:
                        raise
                    break
            os.fsync(f.fileno())

    def release(self):
        if os.path.exists(self.path):
            os.remove(self.path)


class DiskFull:
    def __init__(self, args):
        self.args = args
        self.work = tempfile.mkdtemp(prefix="countershade-full.")
        self.data_dir = os.path.join(self.work, "data")
        self.hot = os.path.join(self.work, "hot")
        self.failures = []
        self.passed = []

    def expect(self, ok, what):
        (self.passed if ok else self.failures).append(what)
        print(("ok    " if ok else "FAIL  ") + what, flush=True)

    def no_leftovers(self, what):
        left = cs.leftover_temporaries(self.data_dir)
        self.expect(not left, "%s: no temporaries or upload parts left %s" % (what, left or ""))

    def job_dirs(self):
        jobs = os.path.join(self.data_dir, "jobs")
        return set(os.listdir(jobs)) if os.path.isdir(jobs) else set()

    def healthy(self, server, what):
        try:
            ok = cs.request(server, "GET", "/healthz", timeout_s=5).status == 200 and server.alive()
        except OSError:
            ok = False
        self.expect(ok, what + ": the server is up and answers /healthz")

    def run(self):
        mounted, error = mount_tmpfs(self.data_dir, "96m")
        if not mounted:
            print("SKIP: cannot mount a tmpfs here (%s); disk-full needs root" % error)
            shutil.rmtree(self.work, ignore_errors=True)
            return SKIP
        hot_mounted = False
        server = None
        try:
            hot_mounted, _ = mount_tmpfs(self.hot, "1m")
            filler = Filler(self.data_dir)
            medium = os.path.join(self.work, "medium.ply")
            small = os.path.join(self.work, "small.ply")
            cs.write_grid_ply(medium, 250, seed=3)
            cs.write_grid_ply(small, 20, seed=4)
            medium_bytes = os.path.getsize(medium)

            server = self.start_server(hot_mounted)
            printing = "--printer" in server.extra_args

            # upload: the body cannot be stored.
            filler.leave(medium_bytes // 3)
            before = self.job_dirs()
            response = cs.upload(server, medium, "medium.ply", {"rays": 16})
            self.expect(response.status == 507 and ENOSPC_TEXT in response.body.decode(errors="replace"),
                        "upload: HTTP %d %s" % (response.status, response.body[:160]))
            self.expect(self.job_dirs() == before, "upload: no job folder for the refused upload")
            self.healthy(server, "upload")
            self.no_leftovers("upload")

            # result: the input fits, the results do not (the PLY, written first, or only the
            # VRML after a complete PLY); sizes from a job that had room.
            filler.release()
            sizes = self.result_sizes(server, medium)
            for label, room in (("result (PLY)", medium_bytes + sizes["result.ply"] // 2),
                                ("result (VRML)", medium_bytes + sizes["result.ply"] + sizes["result.wrl"] // 2)):
                filler.leave(room)
                self.job_fails_for_space(server, medium, label)
                filler.release()

            # full: not a page free; the store must keep answering.
            filler.leave(0)
            response = cs.upload(server, small, "small.ply", {"rays": 16})
            body = response.body.decode(errors="replace")
            self.expect(response.status in (500, 503, 507) and "space" in body.lower(),
                        "full: upload refused with the reason: HTTP %d %s" % (response.status, body[:160]))
            listing = cs.request(server, "GET", "/api/v1/jobs")
            self.expect(listing.status == 200, "full: job list still served (HTTP %d)" % listing.status)
            self.healthy(server, "full")
            self.no_leftovers("full")

            # store: the upload fits, the store's transaction may not.
            filler.release()
            accepted = self.store_full(server, small)
            filler.release()
            server.stop()
            server = self.start_server(hot_mounted)
            for job_id in accepted:
                status = cs.request(server, "GET", "/api/v1/jobs/" + job_id).status
                self.expect(status == 200, "store: job %s answered 201 is kept (HTTP %d)" % (job_id, status))

            # back: space is freed, work resumes.
            filler.release()
            response = cs.upload(server, medium, "medium.ply", {"rays": 16})
            self.expect(response.status == 201, "back: upload accepted (HTTP %d)" % response.status)
            if response.status == 201:
                job_id = response.json()["id"]
                doc = cs.wait_terminal(server, [job_id], 120)[job_id]
                self.expect(doc["state"] == "succeeded", "back: job %s" % doc["state"])
                if doc["state"] == "succeeded":
                    problem = cs.check_results(server, job_id)
                    self.expect(problem is None, "back: results whole (%s)" % (problem or "PLY and VRML parse"))
            self.no_leftovers("back")
            self.builds_store_full(server, small)
            self.no_leftovers("builds")

            if printing:
                self.hot_folder(server, medium)
            else:
                print("skip  hotfolder: %s" % ("this server has no --printer" if hot_mounted
                                               else "no tmpfs for the hot folder"))
            server.stop()
            server = None
        finally:
            if server is not None:
                server.kill9()
            if hot_mounted:
                unmount(self.hot)
            unmount(self.data_dir)
        print("disk full: %d checks passed, %d failed" % (len(self.passed), len(self.failures)))
        if self.failures:
            print("work dir kept: " + self.work)
            return 1
        shutil.rmtree(self.work, ignore_errors=True)
        return 0

    def store_full(self, server, mesh):
        """Uploads with room for the body and 0 .. 15 pages more; returns the ids answered 201."""
        accepted, store_refusals = [], 0
        filler = Filler(self.data_dir)
        for pages in range(16):
            filler.leave(os.path.getsize(mesh) + pages * 4096)
            response = cs.upload(server, mesh, "small.ply", {"rays": 16})
            body = response.body.decode(errors="replace")
            if response.status == 201:
                accepted.append(response.json()["id"])
            else:
                self.expect(response.status in (503, 507) and "space" in body.lower(),
                            "store: %d pages: refused with the reason (HTTP %d %s)"
                            % (pages, response.status, body[:160]))
                store_refusals += "job store" in body
            filler.release()
            self.healthy(server, "store: %d pages" % pages)
        # Space is back: a job whose state change the store could not commit (its queued ->
        # running, or running -> succeeded) must still end, not stay "running" for ever.
        docs = cs.wait_terminal(server, accepted, 60)
        stuck = sorted("%s %s" % (job_id[:8], doc["state"]) for job_id, doc in docs.items()
                       if doc["state"] not in cs.TERMINAL)
        self.expect(not stuck, "store: every job answered 201 ends once space is back %s"
                    % (stuck or ""))
        print("info  store: %d accepted, %d refused by the store itself (SQLITE_FULL)"
              % (len(accepted), store_refusals))
        self.no_leftovers("store")
        return accepted

    def builds_store_full(self, server, mesh):
        """Plans builds of one finished job with 0 .. 15 pages of room: a build answered 201
        whose state change the store could not commit must still end once space is back."""
        response = cs.upload(server, mesh, "small.ply", {"rays": 16, "scale": 10})  # 19 mm wide
        if response.status != 201:
            self.expect(False, "builds: a part to build (HTTP %d)" % response.status)
            return
        job_id = response.json()["id"]
        if cs.wait_terminal(server, [job_id], 120)[job_id]["state"] != "succeeded":
            self.expect(False, "builds: the part's job succeeded")
            return
        accepted = []
        filler = Filler(self.data_dir)
        body = json.dumps({"jobs": [job_id]}).encode()
        for pages in range(16):
            filler.leave(pages * 4096)
            response = cs.request(server, "POST", "/api/v1/builds", body=body,
                                  headers={"Content-Type": "application/json"})
            if response.status == 201:
                accepted.append(response.json()["id"])
            else:
                text = response.body.decode(errors="replace")
                self.expect(response.status in (503, 507) and "space" in text.lower(),
                            "builds: %d pages: refused with the reason (HTTP %d %s)"
                            % (pages, response.status, text[:160]))
            filler.release()
        deadline = time.monotonic() + 60
        states = {}
        while accepted and time.monotonic() < deadline:
            states = {b: cs.request(server, "GET", "/api/v1/builds/" + b).json()["state"]
                      for b in accepted}
            if all(state in cs.TERMINAL for state in states.values()):
                break
            time.sleep(0.1)
        stuck = sorted("%s %s" % (b[:8], state) for b, state in states.items()
                       if state not in cs.TERMINAL)
        self.expect(not stuck, "builds: every build answered 201 ends once space is back %s"
                    % (stuck or ""))
        print("info  builds: %d accepted of 16" % len(accepted))

    def result_sizes(self, server, mesh):
        response = cs.upload(server, mesh, "medium.ply", {"rays": 16})
        job_id = response.json()["id"]
        doc = cs.wait_terminal(server, [job_id], 120)[job_id]
        if doc["state"] != "succeeded":
            raise RuntimeError("a job with room failed: %s" % doc.get("error"))
        folder = os.path.join(self.data_dir, "jobs", job_id)
        return {name: os.path.getsize(os.path.join(folder, name)) for name in ("result.ply", "result.wrl")}

    def job_fails_for_space(self, server, mesh, label):
        response = cs.upload(server, mesh, "medium.ply", {"rays": 16})
        self.expect(response.status == 201, "%s: upload accepted (HTTP %d)" % (label, response.status))
        if response.status != 201:
            return
        job_id = response.json()["id"]
        doc = cs.wait_terminal(server, [job_id], 120)[job_id]
        error = doc.get("error") or {}
        self.expect(doc["state"] == "failed" and error.get("code") == "io_error" and
                    ENOSPC_TEXT in error.get("message", ""),
                    "%s: job failed with the OS error: %s %s" % (label, doc["state"], error))
        for name in ("result.wrl", "result.ply"):
            served = cs.request(server, "GET", "/api/v1/jobs/%s/%s" % (job_id, name)).status
            self.expect(served == 409, "%s: no %s served for the failed job (HTTP %d)" % (label, name, served))
        left = sorted(n for n in os.listdir(os.path.join(self.data_dir, "jobs", job_id))
                      if n.startswith("result") or ".tmp-" in n)
        self.expect(not left, "%s: no result file of the failed job kept %s" % (label, left or ""))
        self.healthy(server, label)
        self.no_leftovers(label)

    def start_server(self, with_printer):
        logs = os.path.join(self.work, "logs")
        # The free-space reserve (default 512 MiB, more than this tmpfs) would answer every
        # upload 507 from its headers; here the disk itself runs full, so the check is off.
        config = os.path.join(self.work, "no-reserve.json")
        with open(config, "w") as f:
            f.write('{"free_space_reserve_bytes": 0}')
        base = ["--config", config]
        if with_printer:
            try:
                return cs.ServerProcess(self.args.server, self.data_dir, logs,
                                        base + ["--printer", "%s=hotfolder:%s" % (PRINTER, self.hot)]).start()
            except RuntimeError:
                pass
        return cs.ServerProcess(self.args.server, self.data_dir, logs, base).start()

    def hot_folder(self, server, mesh):
        # The medium mesh's VRML is several MB; the hot folder holds 1 MB.
        response = cs.upload(server, mesh, "print.ply", {"rays": 16, "print": {"printer": PRINTER}})
        self.expect(response.status == 201, "hotfolder: upload with print accepted (HTTP %d)" % response.status)
        if response.status != 201:
            return
        job_id = response.json()["id"]
        doc = cs.wait_terminal(server, [job_id], 120)[job_id]
        self.expect(doc["state"] == "succeeded", "hotfolder: job %s" % doc["state"])
        if doc["state"] != "succeeded":
            return
        entry = self.wait_spool_final(server, job_id)
        self.expect(entry is not None and entry.get("state") == "failed" and
                    ENOSPC_TEXT in (entry.get("last_error") or ""),
                    "hotfolder: print failed with the OS error: %s" % entry)
        left = os.listdir(self.hot)
        self.expect(not left, "hotfolder: nothing left in the folder %s" % (left or ""))
        self.healthy(server, "hotfolder")
        # Space back (a larger tmpfs over the same folder), send again: delivered once.
        subprocess.run(["mount", "-o", "remount,size=64m", self.hot], check=True)
        again = cs.request(server, "POST", "/api/v1/jobs/%s/print" % job_id,
                           body=b'{"printer": "%s"}' % PRINTER.encode(),
                           headers={"Content-Type": "application/json"})
        self.expect(again.status in (200, 201, 202), "hotfolder: resend accepted (HTTP %d)" % again.status)
        deadline = time.monotonic() + 30
        names = []
        while time.monotonic() < deadline:
            names = [n for n in os.listdir(self.hot) if n.startswith(job_id) and n.endswith(".wrl")]
            if names:
                break
            time.sleep(0.1)
        self.expect(len(names) == 1, "hotfolder: delivered once after space is back %s" % names)

    def wait_spool_final(self, server, job_id, timeout_s=60):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            response = cs.request(server, "GET", "/api/v1/spool")
            if response.status == 200:
                body = response.json()
                entries = body.get("entries", body) if isinstance(body, dict) else body
                mine = [e for e in entries if e.get("job_id") == job_id]
                if mine and mine[-1].get("state") in ("completed", "failed", "canceled"):
                    return mine[-1]
            time.sleep(0.1)
        return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--server", required=True, help="countershade-server binary")
    args = parser.parse_args()
    if not os.access(args.server, os.X_OK):
        sys.exit("no executable %s" % args.server)
    sys.exit(DiskFull(args).run())


if __name__ == "__main__":
    main()
