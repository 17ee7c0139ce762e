#include "api/spool_entry.h"

#include <array>

#include "api/job.h"

namespace countershade::api {
namespace {

constexpr std::array<std::string_view, 5> kSpoolStateNames = {"pending", "sending", "completed",
                                                              "failed", "canceled"};
constexpr std::array<std::string_view, 3> kPrinterStateNames = {"idle", "busy", "offline"};

nlohmann::json timestamp_or_null(const std::optional<std::int64_t>& ms) {
  return ms ? nlohmann::json(format_timestamp(*ms)) : nlohmann::json(nullptr);
}

}  // namespace

std::string_view to_string(SpoolState state) {
  return kSpoolStateNames.at(static_cast<std::size_t>(state));
}

std::optional<SpoolState> spool_state_from_string(std::string_view name) {
  for (std::size_t i = 0; i < kSpoolStateNames.size(); ++i) {
    if (kSpoolStateNames[i] == name) return static_cast<SpoolState>(i);
  }
  return std::nullopt;
}

void to_json(nlohmann::json& json, const SpoolEntry& entry) {
  json = {{"id", entry.id},
          {"job_id", entry.job_id},
          {"printer", entry.printer},
          {"state", to_string(entry.state)},
          {"attempts", entry.attempts},
          {"last_error", entry.last_error},
          {"created_at", format_timestamp(entry.created_ms)},
          {"updated_at", format_timestamp(entry.updated_ms)},
          {"started_at", timestamp_or_null(entry.started_ms)},
          {"finished_at", timestamp_or_null(entry.finished_ms)},
          {"next_attempt_at", timestamp_or_null(entry.next_attempt_ms)},
          {"cancel_requested", entry.cancel_requested},
          {"ticket", entry.ticket}};
  json["queue_ms"] = entry.started_ms ? nlohmann::json(*entry.started_ms - entry.created_ms)
                                      : nlohmann::json(nullptr);
  json["run_ms"] = entry.started_ms && entry.finished_ms
                       ? nlohmann::json(*entry.finished_ms - *entry.started_ms)
                       : nlohmann::json(nullptr);
}

std::string_view to_string(PrinterState state) {
  return kPrinterStateNames.at(static_cast<std::size_t>(state));
}

void to_json(nlohmann::json& json, const PrinterStatus& status) {
  json = {{"name", status.name},
          {"uri", status.uri},
          {"model", status.model.name},
          {"profile", status.model},
          {"state", to_string(status.state)},
          {"last_error", status.last_error},
          {"queue_length", status.queue_length}};
}

}  // namespace countershade::api
