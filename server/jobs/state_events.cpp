#include "server/jobs/state_events.h"

namespace countershade::server {

std::optional<std::uint64_t> next_state_event(sqlite::Database& db, std::string_view owner_table,
                                              const std::string& id,
                                              std::initializer_list<api::JobState> from) {
  auto query =
      db.prepare("SELECT state, event_seq FROM " + std::string(owner_table) + " WHERE id = ?1");
  query.bind(1, id);
  if (!query.step()) return std::nullopt;
  const auto current = api::job_state_from_string(query.column_text_view(0));
  bool allowed = false;
  for (const auto state : from) allowed |= current == state;
  if (!allowed) return std::nullopt;
  return static_cast<std::uint64_t>(query.column_int64(1)) + 1;
}

void append_state_event(sqlite::Database& db, const StateEventTable& where,
                        const api::JobEvent& event) {
  db.prepare("INSERT INTO " + std::string(where.table) + " (" + std::string(where.id_column) +
             ", seq, state, error_code, error_message, at_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6)")
      .bind(1, event.job_id)
      .bind(2, static_cast<std::int64_t>(event.id))
      .bind(3, api::to_string(event.state))
      .bind(4, event.error ? std::optional<std::string>(event.error->code) : std::nullopt)
      .bind(5, event.error ? std::optional<std::string>(event.error->message) : std::nullopt)
      .bind(6, event.at_ms)
      .run();
}

std::vector<api::JobEvent> state_events_after(sqlite::Database& db, const StateEventTable& where,
                                              const std::string& id, std::uint64_t after) {
  auto query = db.prepare("SELECT seq, state, error_code, error_message, at_ms FROM " +
                          std::string(where.table) + " WHERE " + std::string(where.id_column) +
                          " = ?1 AND seq > ?2 ORDER BY seq");
  query.bind(1, id).bind(2, static_cast<std::int64_t>(after));
  std::vector<api::JobEvent> events;
  while (query.step()) {
    api::JobEvent event;
    event.id = static_cast<std::uint64_t>(query.column_int64(0));
    event.job_id = id;
    event.state =
        api::job_state_from_string(query.column_text_view(1)).value_or(api::JobState::failed);
    if (!query.is_null(2)) event.error = api::JobError{query.column_text(2), query.column_text(3)};
    event.at_ms = query.column_int64(4);
    events.push_back(std::move(event));
  }
  return events;
}

}  // namespace countershade::server
