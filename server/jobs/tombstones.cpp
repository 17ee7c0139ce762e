#include "server/jobs/tombstones.h"

namespace countershade::server {

void write_tombstone(sqlite::Database& db, std::string_view table, const std::string& id,
                     const Tombstone& tombstone) {
  db.prepare("INSERT OR REPLACE INTO " + std::string(table) +
             " (id, state, reason, removed_at_ms) VALUES (?1, ?2, ?3, ?4)")
      .bind(1, id)
      .bind(2, api::to_string(tombstone.state))
      .bind(3, tombstone.reason)
      .bind(4, tombstone.removed_at_ms)
      .run();
}

std::optional<Tombstone> read_tombstone(sqlite::Database& db, std::string_view table,
                                        const std::string& id) {
  auto query = db.prepare("SELECT state, reason, removed_at_ms FROM " + std::string(table) +
                          " WHERE id = ?1");
  query.bind(1, id);
  if (!query.step()) return std::nullopt;
  return Tombstone{
      api::job_state_from_string(query.column_text_view(0)).value_or(api::JobState::failed),
      query.column_text(1), query.column_int64(2)};
}

std::optional<Tombstone> remove_into_tombstone(sqlite::Database& db, std::string_view owner_table,
                                               const StateEventTable& events,
                                               std::string_view tombstones, const std::string& id,
                                               std::string_view reason,
                                               std::int64_t removed_at_ms) {
  auto query = db.prepare("SELECT state FROM " + std::string(owner_table) + " WHERE id = ?1");
  query.bind(1, id);
  if (!query.step()) return std::nullopt;
  const auto state = api::job_state_from_string(query.column_text_view(0));
  query.reset();
  if (!state || !api::is_terminal(*state)) return std::nullopt;
  const Tombstone tombstone{*state, std::string(reason), removed_at_ms};
  write_tombstone(db, tombstones, id, tombstone);
  db.prepare("DELETE FROM " + std::string(events.table) + " WHERE " +
             std::string(events.id_column) + " = ?1")
      .bind(1, id)
      .run();
  db.prepare("DELETE FROM " + std::string(owner_table) + " WHERE id = ?1").bind(1, id).run();
  return tombstone;
}

ServiceError gone_error(std::string_view kind, const std::string& id, const Tombstone& tombstone) {
  return ServiceError(ServiceErrorCode::gone, std::string(kind) + " " + id + " was removed (" +
                                                  tombstone.reason + ") after it " +
                                                  std::string(api::to_string(tombstone.state)));
}

}  // namespace countershade::server
