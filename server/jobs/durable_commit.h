#pragma once
// Store writes facing a full disk, for the job and the build services alike.
// - A worker's state change must reach the store: a job's or a build's move out of "running"
//   (or into it) is retried while the disk is full. A worker that gave up instead would leave
//   the row "running" with no worker, or "queued" but out of the in-memory queue, until the
//   next start.
// - A client's new row is refused instead: the transaction rolled back, nothing is kept, and
//   the client may send it again once there is room (507, like an upload that does not fit).

#include <functional>
#include <optional>
#include <string>

#include "api/job.h"
#include "api/job_event.h"

namespace countershade::server {

/// Calls `write` until it returns. A disk-full store error (SQLite's or PostgreSQL's) waits (100
/// ms, doubling to 5 s) and tries again, logging a `store_retry` line on the first failure and
/// every 20th; any other error, or a disk-full one once `stopping()` is true, is rethrown: the next
/// start recovers the row from the state it is in.
std::optional<api::JobEvent> commit_durably(
    const std::string& id, api::JobState to, const std::function<bool()>& stopping,
    const std::function<std::optional<api::JobEvent>()>& write);

/// Calls `insert`; a disk-full store error becomes ServiceError(insufficient_space) saying
/// that the store has no room. Other errors pass unchanged.
api::JobEvent insert_or_refuse(const std::function<api::JobEvent()>& insert);

}  // namespace countershade::server
