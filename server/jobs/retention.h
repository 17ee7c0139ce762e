#pragma once
// Which finished jobs retention removes, as a plain function of the jobs' ages and sizes: first
// every removable job older than the age limit, then the oldest removable ones while all jobs'
// files (those that cannot go included) exceed the budget. The job service gathers the inputs,
// removes what the plan names and logs each removal.

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace countershade::server {

struct RetentionPolicy {
  std::chrono::milliseconds max_age{0};  // 0: no age limit
  std::uint64_t budget_bytes = 0;        // 0: no budget
};

/// One job's folder. Only a finished job that waits for no print is removable.
struct StoredJob {
  std::string id;
  std::int64_t finished_at_ms = 0;  // of a removable job
  std::uint64_t bytes = 0;
  bool removable = false;
};

enum class RemovalReason { deleted, retention_age, retention_budget };
std::string_view removal_reason_name(RemovalReason reason);

struct PlannedRemoval {
  std::string id;
  RemovalReason reason;
};

/// The jobs to remove, oldest finished first.
std::vector<PlannedRemoval> plan_retention(std::vector<StoredJob> jobs,
                                           const RetentionPolicy& policy, std::int64_t now_ms);

}  // namespace countershade::server
