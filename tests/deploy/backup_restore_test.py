#!/usr/bin/env python3
"""The README's backup and restore, done for real.

Runs jobs on a server, backs its data dir up with deploy/backup.sh while the server keeps
working (a job is running and more are uploaded during the backup), restores the backup with
deploy/restore.sh into a new data dir, starts a second server on it, and checks over HTTP that
every job the backup recorded as succeeded is there with whole, parseable results, and that
the job that was running at backup time runs again and succeeds.
    backup_restore_test.py SOURCE_DIR SERVER_BINARY
Exit 77 (skipped) without the sqlite3 command.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import threading

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "support"))
import countershade_http as cs  # noqa: E402


def sqlite_rows(db, sql):
    output = subprocess.run(["sqlite3", db, sql], check=True, capture_output=True,
                            text=True).stdout
    return [line.split("|") for line in output.splitlines()]


def main():
    source_dir, binary = sys.argv[1], sys.argv[2]
    if shutil.which("sqlite3") is None:
        print("SKIP: the sqlite3 command is not installed (Debian package sqlite3)")
        return 77
    failures = []

    def check(condition, what):
        if not condition:
            failures.append(what)

    params = {"rays": 16, "height_mm": 3}
    with tempfile.TemporaryDirectory(prefix="cs-backup-") as work:
        data_a = os.path.join(work, "data-a")
        backup = os.path.join(work, "backup")
        data_b = os.path.join(work, "data-b")
        small = os.path.join(work, "small.ply")
        cs.write_grid_ply(small, 40)
        big = os.path.join(work, "big.ply")
        cs.write_grid_ply(big, 400)  # 160 000 vertices: still running during the backup

        server_a = cs.ServerProcess(binary, data_a, os.path.join(work, "log-a"),
                                    ["--workers", "1"]).start()
        try:
            done = []
            for i in range(3):
                response = cs.upload(server_a, small, "small-%d.ply" % i, params)
                assert response.status == 201, response.body
                done.append(response.json()["id"])
            final = cs.wait_terminal(server_a, done, 60)
            assert all(final[i]["state"] == "succeeded" for i in done), final
            running = cs.upload(server_a, big, "big.ply", dict(params, rays=64, height_mm=1)).json()["id"]
            for _ in range(200):
                if cs.job(server_a, running)["state"] == "running":
                    break
                cs.time.sleep(0.05)

            # Uploads keep arriving while the backup runs.
            stop = threading.Event()
            during = []

            def keep_uploading():
                n = 0
                while not stop.is_set():
                    response = cs.upload(server_a, small, "during-%d.ply" % n, params)
                    if response.status == 201:
                        during.append(response.json()["id"])
                    n += 1
                    cs.time.sleep(0.05)

            uploader = threading.Thread(target=keep_uploading)
            uploader.start()
            try:
                result = subprocess.run([os.path.join(source_dir, "deploy", "backup.sh"), data_a,
                                         backup], capture_output=True, text=True)
            finally:
                stop.set()
                uploader.join()
            print(result.stdout + result.stderr, end="")
            check(result.returncode == 0, "backup.sh exited %d" % result.returncode)
            state_at_backup = dict(sqlite_rows(os.path.join(backup, "countershade.db"),
                                               "SELECT id, state FROM jobs"))
            print("running at backup time: %s; uploaded during it: %d"
                  % (cs.job(server_a, running)["state"], len(during)))
        finally:
            server_a.stop()

        result = subprocess.run([os.path.join(source_dir, "deploy", "restore.sh"), backup,
                                 data_b], capture_output=True, text=True)
        print(result.stdout + result.stderr, end="")
        check(result.returncode == 0, "restore.sh exited %d" % result.returncode)
        # A restore never overwrites: a second one into the same dir is refused.
        again = subprocess.run([os.path.join(source_dir, "deploy", "restore.sh"), backup, data_b],
                               capture_output=True, text=True)
        check(again.returncode != 0, "restore.sh overwrote an existing data dir")

        server_b = cs.ServerProcess(binary, data_b, os.path.join(work, "log-b"),
                                    ["--workers", "1"]).start()
        try:
            for job_id in done:
                check(state_at_backup.get(job_id) == "succeeded",
                      "job %s is %s in the backup" % (job_id, state_at_backup.get(job_id)))
            recorded = list(state_at_backup)
            check(running in recorded, "the running job is not in the backup")
            final = cs.wait_terminal(server_b, recorded, 300)
            for job_id in recorded:
                state = final[job_id]["state"]
                check(state == "succeeded", "restored job %s ends %s: %s"
                      % (job_id, state, final[job_id].get("error")))
                if state == "succeeded":
                    problem = cs.check_results(server_b, job_id)
                    check(problem is None, "restored job %s: %s" % (job_id, problem))
            listed = cs.request(server_b, "GET", "/api/v1/jobs?limit=100").json()
            listed_ids = {j["id"] for j in listed["jobs"]}
            check(set(recorded) <= listed_ids, "the job list misses restored jobs")
            at_backup = sum(1 for s in state_at_backup.values() if s == "succeeded")
            print("restored %d jobs: %d succeeded at backup time, %d queued or running and rerun"
                  % (len(recorded), at_backup, len(recorded) - at_backup))
        finally:
            server_b.stop()

    if failures:
        print("FAIL:\n  " + "\n  ".join(failures))
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
