#pragma once
// One line per event on stderr: "2026-12-13T10:00:00.123Z level message". Thread-safe.
// Callers never pass tokens or request headers.

#include <string_view>

namespace countershade::server {

void log_line(std::string_view level, std::string_view message);
/// Tests silence the log.
void set_log_enabled(bool enabled);

}  // namespace countershade::server
