#pragma once
// What is left of a removed job or build: one row per removal in a table (job_tombstones,
// build_tombstones) with the state it had and why it went, so that its address answers 410
// Gone rather than 404, and a client can tell "removed" from "mistyped". Both stores keep
// them alike; callers hold their store's connection lock and, for writes, its transaction.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "api/job.h"
#include "engine/base/sqlite_database.h"
#include "server/jobs/service_error.h"
#include "server/jobs/state_events.h"

namespace countershade::server {

struct Tombstone {
  api::JobState state;  // when it was removed
  std::string reason;   // "deleted", "retention_age", "retention_budget"
  std::int64_t removed_at_ms = 0;
};

/// The table's columns are id, state, reason, removed_at_ms.
void write_tombstone(sqlite::Database& db, std::string_view table, const std::string& id,
                     const Tombstone& tombstone);
std::optional<Tombstone> read_tombstone(sqlite::Database& db, std::string_view table,
                                        const std::string& id);
/// Deletes the finished owner `id` (a row of `owner_table`, columns id and state) and its state
/// events, and writes its tombstone into `tombstones`; nullopt, with nothing changed, when it is
/// unknown or not finished. The caller holds the writer's lock and commits its transaction.
std::optional<Tombstone> remove_into_tombstone(sqlite::Database& db, std::string_view owner_table,
                                               const StateEventTable& events,
                                               std::string_view tombstones, const std::string& id,
                                               std::string_view reason, std::int64_t removed_at_ms);

/// The 410 a removed job's or build's address answers: "job ID was removed (deleted) after it
/// succeeded". `kind` is "job" or "build".
ServiceError gone_error(std::string_view kind, const std::string& id, const Tombstone& tombstone);

}  // namespace countershade::server
