#include "server/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>
#include <string>

#include "api/job.h"
#include "server/job_store.h"

namespace countershade::server {
namespace {
std::atomic<bool> enabled{true};
std::mutex output_mutex;
}  // namespace

void set_log_enabled(bool value) {
  enabled = value;
}

void log_line(std::string_view level, std::string_view message) {
  if (!enabled) return;
  const std::string line = api::format_timestamp(now_ms()) + " " + std::string(level) + " " +
                           std::string(message) + "\n";
  std::lock_guard lock(output_mutex);
  std::fputs(line.c_str(), stderr);
}

}  // namespace countershade::server
