#include "server/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>
#include <string>

#include "api/job.h"
#include "printer/spool/spooler.h"
#include "server/jobs/job_store.h"

namespace countershade::server {
namespace {
std::atomic<bool> enabled{true};
std::mutex output_mutex;

bool plain(unsigned char c) {
  return c > 0x20 && c < 0x7f && c != '"' && c != '\\' && c != '=';
}

// Control characters as escapes; inside quotes also the quote and the backslash.
std::string escaped(std::string_view text, bool quoted) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (quoted && (c == '"' || c == '\\')) {
      out.push_back('\\');
      out.push_back(ch);
      continue;
    }
    switch (c) {
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char hex[5];
          std::snprintf(hex, sizeof hex, "\\x%02x", c);
          out += hex;
        } else {
          out.push_back(ch);  // UTF-8 bytes stay as they are
        }
    }
  }
  return out;
}

}  // namespace

void set_log_enabled(bool value) {
  enabled = value;
}

void log_line(std::string_view level, std::string_view message) {
  if (!enabled) return;
  const std::string line = api::format_timestamp(now_ms()) + " " + std::string(level) + " " +
                           escaped(message, false) + "\n";
  std::lock_guard lock(output_mutex);
  std::fputs(line.c_str(), stderr);
}

std::string log_value(std::string_view text) {
  bool is_plain = !text.empty();
  for (const char c : text) is_plain = is_plain && plain(static_cast<unsigned char>(c));
  if (is_plain) return std::string(text);
  return "\"" + escaped(text, true) + "\"";
}

std::string log_seconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", seconds);
  return text;
}

void log_job_event(std::string_view level, std::string_view job_id, std::string_view event,
                   std::initializer_list<LogField> fields) {
  std::string message = "job=" + log_value(job_id) + " event=" + std::string(event);
  for (const auto& field : fields) {
    message += " " + std::string(field.key) + "=" + log_value(field.value);
  }
  log_line(level, message);
}

void log_spool_change(const printer::SpoolEntry& entry) {
  using printer::SpoolState;
  const std::string entry_id = std::to_string(entry.id);
  const std::string attempts = std::to_string(entry.attempts);
  switch (entry.state) {
    case SpoolState::pending:
      // attempts == 0: just spooled (logged by whoever spooled it, with how).
      if (entry.attempts > 0) {
        log_job_event("warning", entry.job_id, "print_retry",
                      {{"printer", entry.printer},
                       {"entry", entry_id},
                       {"attempt", attempts},
                       {"error", entry.last_error}});
      }
      break;
    case SpoolState::sending:
      if (!entry.cancel_requested) {
        log_job_event("info", entry.job_id, "print_sending",
                      {{"printer", entry.printer}, {"entry", entry_id}, {"attempt", attempts}});
      }
      break;
    case SpoolState::completed:
      log_job_event("info", entry.job_id, "printed",
                    {{"printer", entry.printer}, {"entry", entry_id}, {"attempts", attempts}});
      break;
    case SpoolState::failed:
      log_job_event("warning", entry.job_id, "print_failed",
                    {{"printer", entry.printer},
                     {"entry", entry_id},
                     {"attempts", attempts},
                     {"error", entry.last_error}});
      break;
    case SpoolState::canceled:
      log_job_event("info", entry.job_id, "print_canceled",
                    {{"printer", entry.printer}, {"entry", entry_id}});
      break;
  }
}

}  // namespace countershade::server
