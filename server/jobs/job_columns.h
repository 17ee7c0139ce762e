#pragma once
// The jobs table's columns as both stores read them (sqlite_job_store, pg_job_store): one list
// and one mapping of positions to api::Job fields, so that the two stores cannot disagree
// about which column is which.

#include <cstdint>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "api/job.h"

namespace countershade::server {

inline constexpr std::string_view kJobColumns =
    "id, state, filename, format, size_bytes, vertex_count, face_count, sha256, params, "
    "report, error_code, error_message, cancel_requested, attempts, created_at_ms, "
    "started_at_ms, finished_at_ms, seq";

/// A row selected with kJobColumns as a Job. Row reads column i of the current row: text(i),
/// text_view(i), int64(i), optional_int64(i), is_null(i) and boolean(i); each store adapts its
/// own result type.
template <class Row>
api::Job job_from_columns(const Row& row) {
  const auto count = [&](int column) -> std::optional<std::uint64_t> {
    const auto value = row.optional_int64(column);
    if (!value) return std::nullopt;
    return static_cast<std::uint64_t>(*value);
  };
  api::Job job;
  job.id = row.text(0);
  job.state = api::job_state_from_string(row.text_view(1)).value_or(api::JobState::failed);
  job.filename = row.text(2);
  job.format = row.text(3);
  job.size_bytes = static_cast<std::uint64_t>(row.int64(4));
  job.vertex_count = count(5);
  job.face_count = count(6);
  job.sha256 = row.text(7);
  job.params = nlohmann::json::parse(row.text_view(8));
  if (!row.is_null(9)) job.report = nlohmann::json::parse(row.text_view(9));
  if (!row.is_null(10)) job.error = api::JobError{row.text(10), row.text(11)};
  job.cancel_requested = row.boolean(12);
  job.attempts = static_cast<int>(row.int64(13));
  job.created_at_ms = row.int64(14);
  job.started_at_ms = row.optional_int64(15);
  job.finished_at_ms = row.optional_int64(16);
  return job;
}

}  // namespace countershade::server
