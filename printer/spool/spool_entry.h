#pragma once
// A spool entry, one print of one job on one printer, and its IPP states; shared by the
// spooler (spooler.h) and the stores that keep its entries (spool_store.h).

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "engine/base/errors.h"

namespace countershade::printer {

enum class SpoolState { pending, sending, completed, failed, canceled };
std::string_view state_name(SpoolState state);
std::optional<SpoolState> state_from_name(std::string_view name);
inline bool is_final(SpoolState s) {
  return s == SpoolState::completed || s == SpoolState::failed || s == SpoolState::canceled;
}

struct SpoolEntry {
  std::int64_t id = 0;
  std::string job_id;
  std::string printer;
  std::filesystem::path print_file;
  nlohmann::json ticket;
  SpoolState state = SpoolState::pending;
  int attempts = 0;
  std::string last_error;  // the last attempt's message (also kept once the entry completes)
  // Milliseconds since the Unix epoch.
  std::int64_t created_ms = 0;
  std::int64_t updated_ms = 0;
  std::optional<std::int64_t> started_ms;       // first attempt began
  std::optional<std::int64_t> finished_ms;      // reached a final state
  std::optional<std::int64_t> next_attempt_ms;  // pending after a retry: not before this
  bool cancel_requested = false;
};

/// submit() refused: the spooler is stopping or full. The server answers 503.
class SpoolRefused : public Error {
 public:
  using Error::Error;
};

}  // namespace countershade::printer
