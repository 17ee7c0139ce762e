#pragma once
// The state events and tombstones of jobs and builds as both PostgreSQL stores read them
// (pg_job_store, pg_build_store), as state_events.h and tombstones.h do for SQLite: the tables
// differ only in their names and owner-id column. Callers hold their connection's lock.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/job_event.h"
#include "server/jobs/tombstones.h"
#include "server/storage/pg_connection.h"

namespace countershade::server {

/// Events of `id` in `table` (columns id_column, seq, state, error_code, error_message,
/// at_ms) numbered above `after`, oldest first.
std::vector<api::JobEvent> pg_state_events_after(pg::Connection& connection, std::string_view table,
                                                 std::string_view id_column, const std::string& id,
                                                 std::uint64_t after);
/// The tombstone of `id` in `table` (columns id, state, reason, removed_at_ms).
std::optional<Tombstone> pg_read_tombstone(pg::Connection& connection, std::string_view table,
                                           const std::string& id);

/// The names one removal touches: the owners' table ("jobs"), its events' table and their
/// owner-id column, and its tombstones' table.
struct PgRemovalTables {
  std::string_view owners;
  std::string_view events;
  std::string_view events_id_column;
  std::string_view tombstones;
};

/// Deletes a finished owner's row and its events and writes its tombstone, in one statement:
/// all or nothing. nullopt when `id` is unknown or not finished.
std::optional<Tombstone> pg_remove_into_tombstone(pg::Connection& connection,
                                                  const PgRemovalTables& tables,
                                                  const std::string& id, std::string_view reason,
                                                  std::int64_t removed_at_ms);

}  // namespace countershade::server
