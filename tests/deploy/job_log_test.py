#!/usr/bin/env python3
"""The server's log tells each job's story in one line per event (server/log.h).

Starts the real countershade-server with a hot-folder printer, over real HTTP runs a job that
succeeds and is auto-printed, one that fails in the engine (a truncated PLY whose header is
fine) and one canceled while queued, stops the server, and reads its stderr: every line is
"TIMESTAMP LEVEL MESSAGE" (nothing spans lines), and each job has its events in order with
the right figures.
    job_log_test.py SERVER_BINARY
"""
import os
import re
import shlex
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "support"))
import countershade_http as cs  # noqa: E402

LINE = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z (info|warning|error) (.+)$")
STAGES = {"read", "prepare", "cleaning", "size", "sizing", "ambient_occlusion", "scattering",
          "colour", "color", "counter_shading", "write", "output", "estimate", "preview",
          "detail_score"}


def events_by_job(log_text):
    """{job id: [(event, {key: value}), ...]} in log order; fails on a line of another shape."""
    jobs = {}
    for number, line in enumerate(log_text.splitlines(), 1):
        match = LINE.match(line)
        assert match, "log line %d is not 'TIMESTAMP LEVEL MESSAGE': %r" % (number, line)
        message = match.group(2)
        if not message.startswith("job="):
            continue
        fields = dict(token.split("=", 1) for token in shlex.split(message))
        jobs.setdefault(fields.pop("job"), []).append((fields.pop("event"), fields))
    return jobs


def names(events):
    return [event for event, _ in events]


def main():
    binary = sys.argv[1]
    failures = []

    def check(condition, what):
        if not condition:
            failures.append(what)

    with tempfile.TemporaryDirectory(prefix="cs-job-log-") as work:
        hot = os.path.join(work, "hot")
        os.makedirs(hot)
        server = cs.ServerProcess(binary, os.path.join(work, "data"), work,
                                  ["--workers", "1", "--printer", "lab=hotfolder:" + hot])
        server.start()
        try:
            good = os.path.join(work, "grid.ply")
            vertices, _ = cs.write_grid_ply(good, 60)
            bad = os.path.join(work, "truncated.ply")
            with open(good, "rb") as f:
                data = f.read()
            with open(bad, "wb") as f:
                f.write(data[:len(data) // 2])
            params = {"rays": 16, "height_mm": 3}
            ok = cs.upload(server, good, "grid.ply", dict(params, print={"printer": "lab"}))
            assert ok.status == 201, ok.body
            ok_id = ok.json()["id"]
            # Queued behind the first job (one worker), then canceled.
            queued = cs.upload(server, good, "queued.ply", params)
            assert queued.status == 201, queued.body
            queued_id = queued.json()["id"]
            canceled = cs.request(server, "DELETE", "/api/v1/jobs/" + queued_id)
            check(canceled.status in (200, 202), "DELETE answered %d" % canceled.status)
            failing = cs.upload(server, bad, "truncated.ply", params)
            assert failing.status == 201, failing.body
            failing_id = failing.json()["id"]
            final = cs.wait_terminal(server, [ok_id, queued_id, failing_id], 120)
            check(final[ok_id]["state"] == "succeeded", "first job: %s" % final[ok_id]["state"])
            check(final[queued_id]["state"] == "canceled", "second job: %s" % final[queued_id])
            check(final[failing_id]["state"] == "failed", "third job: %s" % final[failing_id])
            # The auto-print lands in the hot folder (no pickup wait): wait until the spool
            # says so, so that its "printed" line is in the log before the server stops (a
            # fixed pause was too short when the whole suite loaded the machine).
            entry = {}
            for _ in range(400):
                entry = cs.job(server, ok_id).get("spool_entry") or {}
                if entry.get("state") in ("completed", "failed", "canceled"):
                    break
                cs.time.sleep(0.05)
            check(entry.get("state") == "completed", "first job's print: %s" % entry)
            # The spool's listener logs "printed" after the store's commit that the API shows.
            for _ in range(100):
                with open(os.path.join(work, "server.log"), encoding="utf-8") as f:
                    if any(ok_id in line and "event=printed" in line for line in f):
                        break
                cs.time.sleep(0.05)
        finally:
            server.stop()
        with open(os.path.join(work, "server.log"), encoding="utf-8") as f:
            log_text = f.read()

    print(log_text, end="")
    jobs = events_by_job(log_text)

    ok_events = jobs.get(ok_id, [])
    check(names(ok_events)[:2] == ["accepted", "started"], "first job: %s" % names(ok_events))
    accepted = dict(ok_events).get("accepted", {})
    check(accepted.get("file") == "grid.ply", "accepted file: %s" % accepted)
    check(accepted.get("bytes") == str(len(data)), "accepted bytes: %s" % accepted)
    check(accepted.get("vertices") == str(vertices), "accepted vertices: %s" % accepted)
    stages = [fields["stage"] for event, fields in ok_events if event == "stage"]
    check(len(stages) >= 3 and len(set(stages)) == len(stages),
          "stages logged once each: %s" % stages)
    check("ambient_occlusion" in stages, "ambient_occlusion stage: %s" % stages)
    succeeded = dict(ok_events).get("succeeded", {})
    check(re.fullmatch(r"\d+\.\d", succeeded.get("seconds", "")) is not None,
          "succeeded seconds: %s" % succeeded)
    check(succeeded.get("vertices") == str(vertices), "succeeded vertices: %s" % succeeded)
    expected_tail = ["succeeded", "spooled", "print_sending", "printed"]
    tail = [e for e in names(ok_events) if e in expected_tail]
    check(tail == expected_tail, "print events of the first job: %s" % names(ok_events))
    spooled = dict(ok_events).get("spooled", {})
    check(spooled.get("printer") == "lab" and spooled.get("auto") == "yes",
          "spooled: %s" % spooled)

    queued_events = names(jobs.get(queued_id, []))
    check(queued_events[:1] == ["accepted"] and "canceled" in queued_events
          and "succeeded" not in queued_events, "canceled job: %s" % queued_events)

    failing_events = jobs.get(failing_id, [])
    check(names(failing_events)[:2] == ["accepted", "started"]
          and names(failing_events)[-1] == "failed", "failed job: %s" % names(failing_events))
    failed = dict(failing_events).get("failed", {})
    check(failed.get("code") and failed.get("message"), "failed code and message: %s" % failed)

    if failures:
        print("FAIL:\n  " + "\n  ".join(failures))
        return 1
    print("PASS: %d log lines, %d jobs" % (len(log_text.splitlines()), len(jobs)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
