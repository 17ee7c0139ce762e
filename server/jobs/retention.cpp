#include "server/jobs/retention.h"

#include <algorithm>

namespace countershade::server {

std::string_view removal_reason_name(RemovalReason reason) {
  switch (reason) {
    case RemovalReason::deleted:
      return "deleted";
    case RemovalReason::retention_age:
      return "retention_age";
    case RemovalReason::retention_budget:
      return "retention_budget";
  }
  return "deleted";
}

std::vector<PlannedRemoval> plan_retention(std::vector<StoredJob> jobs,
                                           const RetentionPolicy& policy, std::int64_t now_ms) {
  std::uint64_t total = 0;
  for (const auto& job : jobs) total += job.bytes;
  std::erase_if(jobs, [](const StoredJob& job) { return !job.removable; });
  std::stable_sort(jobs.begin(), jobs.end(), [](const StoredJob& a, const StoredJob& b) {
    return a.finished_at_ms < b.finished_at_ms;
  });
  std::vector<PlannedRemoval> plan;
  for (const auto& job : jobs) {
    const bool too_old =
        policy.max_age.count() > 0 && now_ms - job.finished_at_ms >= policy.max_age.count();
    const bool over_budget = policy.budget_bytes > 0 && total > policy.budget_bytes;
    // Oldest first, so the first job that is neither too old nor over the budget ends the plan.
    if (!too_old && !over_budget) break;
    plan.push_back(
        {job.id, too_old ? RemovalReason::retention_age : RemovalReason::retention_budget});
    total -= job.bytes;
  }
  return plan;
}

}  // namespace countershade::server
