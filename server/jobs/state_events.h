#pragma once
// The state events of a job or a build, as both stores keep them: one row per state change in
// a table (job_events, build_events) keyed by the owner's id and the event's number, so that a
// client's Last-Event-ID survives restarts. Callers hold their store's connection lock.

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/job_event.h"
#include "engine/base/sqlite_database.h"

namespace countershade::server {

/// Where a store keeps its events: the table and its owner-id column.
struct StateEventTable {
  std::string_view table;      // "job_events"
  std::string_view id_column;  // "job_id"
};

/// The number of the next state event of `id`, whose row in `owner_table` (jobs, builds; with
/// columns id, state, event_seq) must be in one of `from`; nullopt when it is not, or unknown.
std::optional<std::uint64_t> next_state_event(sqlite::Database& db, std::string_view owner_table,
                                              const std::string& id,
                                              std::initializer_list<api::JobState> from);
void append_state_event(sqlite::Database& db, const StateEventTable& where,
                        const api::JobEvent& event);
/// Events with a number above `after`, oldest first.
std::vector<api::JobEvent> state_events_after(sqlite::Database& db, const StateEventTable& where,
                                              const std::string& id, std::uint64_t after);

}  // namespace countershade::server
