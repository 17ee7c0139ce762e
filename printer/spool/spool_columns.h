#pragma once
// The spool_entries table's columns as both spool stores read them (sqlite_spool_store,
// server/jobs/pg_spool_store): one list and one mapping of positions to fields, so that the
// two stores cannot disagree about which column is which.

#include <string_view>

#include <nlohmann/json.hpp>

#include "printer/spool/spool_store.h"

namespace countershade::printer {

inline constexpr std::string_view kSpoolColumns =
    "id, job_id, printer, print_file, ticket, state, attempts, last_error, created_ms, "
    "updated_ms, started_ms, finished_ms, next_attempt_ms, cancel_requested, delivered_ms";

/// A row selected with kSpoolColumns. Row reads column i of the current row: text(i),
/// text_view(i), int64(i), optional_int64(i), is_null(i) and boolean(i); each store adapts its
/// own result type.
template <class Row>
StoredEntry spool_entry_from_columns(const Row& row) {
  StoredEntry stored;
  SpoolEntry& e = stored.entry;
  e.id = row.int64(0);
  e.job_id = row.text(1);
  e.printer = row.text(2);
  e.print_file = row.text(3);
  e.ticket = nlohmann::json::parse(row.text_view(4), nullptr, false);
  if (e.ticket.is_discarded()) e.ticket = nlohmann::json::object();
  e.state = state_from_name(row.text_view(5)).value_or(SpoolState::failed);
  e.attempts = static_cast<int>(row.int64(6));
  e.last_error = row.text(7);
  e.created_ms = row.int64(8);
  e.updated_ms = row.int64(9);
  e.started_ms = row.optional_int64(10);
  e.finished_ms = row.optional_int64(11);
  e.next_attempt_ms = row.optional_int64(12);
  e.cancel_requested = row.boolean(13);
  stored.delivered = !row.is_null(14);
  return stored;
}

}  // namespace countershade::printer
