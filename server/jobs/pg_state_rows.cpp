#include "server/jobs/pg_state_rows.h"

namespace countershade::server {

std::vector<api::JobEvent> pg_state_events_after(pg::Connection& connection, std::string_view table,
                                                 std::string_view id_column, const std::string& id,
                                                 std::uint64_t after) {
  const auto rows = connection.exec("SELECT seq, state, error_code, error_message, at_ms FROM " +
                                        std::string(table) + " WHERE " + std::string(id_column) +
                                        " = $1 AND seq > $2 ORDER BY seq",
                                    {id, static_cast<std::int64_t>(after)});
  std::vector<api::JobEvent> events;
  events.reserve(static_cast<std::size_t>(rows.rows()));
  for (int row = 0; row < rows.rows(); ++row) {
    api::JobEvent event;
    event.id = static_cast<std::uint64_t>(rows.int64(row, 0));
    event.job_id = id;
    event.state =
        api::job_state_from_string(rows.text_view(row, 1)).value_or(api::JobState::failed);
    if (!rows.is_null(row, 2)) event.error = api::JobError{rows.text(row, 2), rows.text(row, 3)};
    event.at_ms = rows.int64(row, 4);
    events.push_back(std::move(event));
  }
  return events;
}

std::optional<Tombstone> pg_read_tombstone(pg::Connection& connection, std::string_view table,
                                           const std::string& id) {
  const auto rows = connection.exec(
      "SELECT state, reason, removed_at_ms FROM " + std::string(table) + " WHERE id = $1", {id});
  if (rows.rows() == 0) return std::nullopt;
  return Tombstone{api::job_state_from_string(rows.text_view(0, 0)).value_or(api::JobState::failed),
                   rows.text(0, 1), rows.int64(0, 2)};
}

std::optional<Tombstone> pg_remove_into_tombstone(pg::Connection& connection,
                                                  const PgRemovalTables& tables,
                                                  const std::string& id, std::string_view reason,
                                                  std::int64_t removed_at_ms) {
  const auto rows = connection.exec(
      "WITH removed AS (DELETE FROM " + std::string(tables.owners) +
          " WHERE id = $1 AND state IN ('succeeded', 'failed', 'canceled') RETURNING id, state),"
          " events AS (DELETE FROM " +
          std::string(tables.events) + " WHERE " + std::string(tables.events_id_column) +
          " IN (SELECT id FROM removed))"
          " INSERT INTO " +
          std::string(tables.tombstones) +
          " (id, state, reason, removed_at_ms) SELECT id, state, $2, $3 FROM removed"
          " ON CONFLICT (id) DO UPDATE SET state = excluded.state, reason = excluded.reason,"
          " removed_at_ms = excluded.removed_at_ms RETURNING state",
      {id, reason, removed_at_ms});
  if (rows.rows() == 0) return std::nullopt;
  return Tombstone{api::job_state_from_string(rows.text_view(0, 0)).value_or(api::JobState::failed),
                   std::string(reason), removed_at_ms};
}

}  // namespace countershade::server
