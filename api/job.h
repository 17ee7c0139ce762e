#pragma once
// A job as the API shows it (GET /api/v1/jobs/{id}). Durations are in seconds, sizes in
// bytes, progress is a fraction in [0, 1], timestamps are RFC 3339 UTC strings in JSON and
// milliseconds since the Unix epoch in C++.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/spool_entry.h"

namespace countershade::api {

enum class JobState { queued, running, succeeded, failed, canceled };

std::string_view to_string(JobState state);
/// The state a lower-case name denotes, if any.
std::optional<JobState> job_state_from_string(std::string_view name);
/// succeeded, failed and canceled never change again.
bool is_terminal(JobState state);

struct JobError {
  std::string code;     // stable, machine-readable ("unreadable_mesh", "does_not_fit", ...)
  std::string message;  // for people; names the file position or parameter
};

/// The newest spool entry of a job, in short; see GET /api/v1/spool/{id} (api/spool_entry.h).
struct JobSpoolEntry {
  std::int64_t id = 0;
  std::string printer;
  SpoolState state = SpoolState::pending;
};

/// A print the job's params asked for ("print": {"printer": NAME}) that the spool could not
/// take yet (full, printer not configured, spooler refusing): tried again with backoff until
/// it is spooled; while it waits the job is "waiting to print" and retention keeps it.
struct AutoPrintRetry {
  std::string printer;
  int attempts = 0;                  // failed attempts so far (1 after the first)
  std::string last_error;            // the last attempt's reason, without any server path
  std::int64_t next_attempt_ms = 0;  // not tried again before this
};

/// A print to a printer with auto-batching on (issue 14): it waits until due_ms (the printer's
/// oldest waiting print's start plus its auto_batch_minutes), then goes into a build with the
/// others, printed as one spool entry.
struct AutoBatch {
  std::string printer;
  std::int64_t waiting_since_ms = 0;
  std::int64_t due_ms = 0;                     // the batch is planned no earlier
  std::optional<std::string> build_id;         // once its batch was planned
  std::optional<std::int64_t> spool_entry_id;  // once that build was spooled
};

struct Job {
  std::string id;  // 32 lower-case hex digits
  JobState state = JobState::queued;
  std::string stage;                           // engine stage while running, "" otherwise
  double progress = 0;                         // of the current stage
  std::optional<std::int64_t> queue_position;  // 0 = next to run; only while queued
  std::string filename;                        // as uploaded, sanitised
  std::string format;                          // "ply", "obj", ...
  std::uint64_t size_bytes = 0;
  std::optional<std::uint64_t> vertex_count;  // as the file's header declares
  std::optional<std::uint64_t> face_count;
  std::string sha256;                                // hex of the stored upload
  nlohmann::json params = nlohmann::json::object();  // as applied (every key)
  nlohmann::json report;                             // the engine's report; null until succeeded
  std::optional<JobError> error;
  bool cancel_requested = false;
  int attempts = 0;  // runs started (restarts count again)
  std::int64_t created_at_ms = 0;
  std::optional<std::int64_t> started_at_ms;
  std::optional<std::int64_t> finished_at_ms;
  std::optional<JobSpoolEntry> spool_entry;        // once the job was sent to a printer
  std::optional<AutoPrintRetry> auto_print_retry;  // while its auto-print waits to be retried
  std::optional<AutoBatch> auto_batch;             // its newest print to an auto-batching printer
  // A succeeded job's downloads, by name under /api/v1/jobs/{id}/ ("result.wrl", "result.zip"
  // for a textured result, ...); left out of the document when empty.
  std::vector<std::string> results;
};

/// Milliseconds since the epoch as "2026-12-13T10:00:00.123Z", and back (throws on bad text).
std::string format_timestamp(std::int64_t ms);
std::int64_t parse_timestamp(std::string_view text);

/// {"printer", "attempts", "last_error", "next_attempt_at"}.
void to_json(nlohmann::json& json, const AutoPrintRetry& retry);
void from_json(const nlohmann::json& json, AutoPrintRetry& retry);
/// {"printer", "waiting_since", "due_at", "build_id" (or null), "spool_entry_id" (or null)}.
void to_json(nlohmann::json& json, const AutoBatch& batch);
void from_json(const nlohmann::json& json, AutoBatch& batch);
void to_json(nlohmann::json& json, const Job& job);
void from_json(const nlohmann::json& json, Job& job);

}  // namespace countershade::api
