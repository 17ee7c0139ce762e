#pragma once
// The spool as the API shows it: an entry of the print spool (GET /api/v1/spool/{id}) and a
// printer's status (GET /api/v1/printers). Timestamps are milliseconds since the Unix epoch in
// C++ and RFC 3339 UTC strings in JSON, durations are in milliseconds.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "api/printer_model.h"

namespace countershade::api {

/// IPP's job states: pending -> sending -> completed | failed | canceled.
enum class SpoolState { pending, sending, completed, failed, canceled };

std::string_view to_string(SpoolState state);
/// The state a lower-case name denotes, if any.
std::optional<SpoolState> spool_state_from_string(std::string_view name);

struct SpoolEntry {
  std::int64_t id = 0;  // 1, 2, ...
  std::string job_id;
  std::string printer;
  SpoolState state = SpoolState::pending;
  int attempts = 0;
  std::string last_error;  // the last attempt's message
  std::int64_t created_ms = 0;
  std::int64_t updated_ms = 0;
  std::optional<std::int64_t> started_ms;       // first attempt began
  std::optional<std::int64_t> finished_ms;      // reached a final state
  std::optional<std::int64_t> next_attempt_ms;  // pending after a retry: not before this
  bool cancel_requested = false;
  nlohmann::json ticket = nlohmann::json::object();  // the job ticket the printer receives
};

/// {"id", "job_id", "printer", "state", "attempts", "last_error", "created_at", "updated_at",
///  "started_at", "finished_at", "next_attempt_at" (RFC 3339 UTC or null), "cancel_requested",
///  "queue_ms" (created to first send), "run_ms" (first send to final), "ticket"}
void to_json(nlohmann::json& json, const SpoolEntry& entry);

enum class PrinterState { idle, busy, offline };

std::string_view to_string(PrinterState state);

struct PrinterStatus {
  std::string name;
  std::string uri;
  PrinterModel model;  // its profile; "model" in JSON is the profile's name
  PrinterState state = PrinterState::idle;
  std::string last_error;
  std::size_t queue_length = 0;  // pending + sending
};

/// {"name", "uri", "model" (the profile's name), "profile" (printer_model.h), "state",
///  "last_error", "queue_length"}
void to_json(nlohmann::json& json, const PrinterStatus& status);

}  // namespace countershade::api
