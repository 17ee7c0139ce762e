#pragma once
// The builds table's columns as both build stores read them (sqlite_build_store,
// pg_build_store): one list and one mapping of positions to api::Build fields, so that the two
// stores cannot disagree about which column is which (as job_columns.h for jobs).

#include <string_view>

#include <nlohmann/json.hpp>

#include "api/build.h"

namespace countershade::server {

inline constexpr std::string_view kBuildColumns =
    "id, state, jobs, printer, gap_mm, rotate, report, left_over_jobs, builds_needed,"
    " error_code, error_message, cancel_requested, attempts, created_at_ms, started_at_ms,"
    " finished_at_ms";

/// A row selected with kBuildColumns as a Build. Row reads column i of the current row:
/// text(i), text_view(i), int64(i), optional_int64(i), real(i), is_null(i) and boolean(i).
template <class Row>
api::Build build_from_columns(const Row& row) {
  const auto job_ids = [&](int column) {
    return nlohmann::json::parse(row.text_view(column)).template get<std::vector<std::string>>();
  };
  api::Build build;
  build.id = row.text(0);
  build.state = api::job_state_from_string(row.text_view(1)).value_or(api::JobState::failed);
  build.request.jobs = job_ids(2);
  if (!row.is_null(3)) build.request.printer = row.text(3);
  build.request.gap_mm = row.real(4);
  build.request.rotate =
      api::build_rotation_from_string(row.text_view(5)).value_or(api::BuildRotation::none);
  if (!row.is_null(6)) build.report = nlohmann::json::parse(row.text_view(6));
  if (!row.is_null(7)) build.left_over_jobs = job_ids(7);
  if (!row.is_null(8)) build.builds_needed = static_cast<int>(row.int64(8));
  if (!row.is_null(9)) build.error = api::JobError{row.text(9), row.text(10)};
  build.cancel_requested = row.boolean(11);
  build.attempts = static_cast<int>(row.int64(12));
  build.created_at_ms = row.int64(13);
  build.started_at_ms = row.optional_int64(14);
  build.finished_at_ms = row.optional_int64(15);
  return build;
}

}  // namespace countershade::server
