#include "server/jobs/job_store.h"

#include <chrono>

namespace countershade::server {

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace countershade::server
