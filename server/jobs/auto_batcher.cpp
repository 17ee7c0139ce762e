#include "server/jobs/auto_batcher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "server/jobs/job_store.h"
#include "server/jobs/service_error.h"
#include "server/log.h"

namespace countershade::server {
namespace {

using api::JobState;

// While a batch build is being planned, or the spool could not take it, look again this often.
constexpr std::chrono::milliseconds kSettlePoll{200};
// On a shared store other api nodes add waits too, unheard of here: the rounds look this often.
constexpr std::chrono::milliseconds kSharedPoll{1'000};

}  // namespace

AutoBatcher::AutoBatcher(JobService& jobs, BuildService& builds) : jobs_(jobs), builds_(builds) {
  jobs_.set_auto_batch(
      {.enqueue = [this](const std::string& job_id, const std::string& printer,
                         bool renew) { return enqueue(job_id, printer, renew); },
       .find = [this](const std::string& job_id) { return find(job_id); },
       .holds = [this](const std::string& job_id) { return builds_.store().batch_holds(job_id); }});
}

AutoBatcher::~AutoBatcher() {
  stop();
  jobs_.set_auto_batch({});
}

void AutoBatcher::start() {
  if (thread_.joinable()) return;
  thread_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

void AutoBatcher::stop() {
  if (!thread_.joinable()) return;
  thread_.request_stop();
  thread_.join();
}

std::optional<std::int64_t> AutoBatcher::window_ms(const std::string& printer) const {
  for (const auto& p : jobs_.printing().printers()) {
    if (p.name == printer) return std::llround(p.auto_batch_minutes * 60'000.0);
  }
  return std::nullopt;
}

std::optional<api::AutoBatch> AutoBatcher::enqueue(const std::string& job_id,
                                                   const std::string& printer, bool renew) {
  const auto window = window_ms(printer);
  if (!window || *window <= 0) return std::nullopt;
  const auto wait = builds_.store().add_batch_wait(job_id, printer, now_ms(), renew);
  {
    std::lock_guard lock(mutex_);
    ++changes_;
  }
  wake_.notify_all();
  log_job_event("info", job_id, "batch_wait",
                {{"printer", printer}, {"build", wait.build_id.value_or("")}});
  return find(job_id);
}

std::optional<api::AutoBatch> AutoBatcher::find(const std::string& job_id) {
  const auto wait = builds_.store().batch_wait(job_id);
  if (!wait) return std::nullopt;
  api::AutoBatch batch;
  batch.printer = wait->printer;
  batch.waiting_since_ms = wait->waiting_since_ms;
  batch.build_id = wait->build_id;
  // The batch is due when the printer's oldest waiting print has waited the window.
  std::int64_t oldest = wait->waiting_since_ms;
  if (!wait->build_id) {
    for (const auto& other : builds_.store().waiting_prints()) {
      if (other.printer == wait->printer) oldest = std::min(oldest, other.waiting_since_ms);
    }
  }
  batch.due_ms = oldest + window_ms(wait->printer).value_or(0);
  if (wait->build_id) {
    if (const auto entry = jobs_.printing().newest_entry(*wait->build_id)) {
      batch.spool_entry_id = entry->id;
    }
  }
  return batch;
}

std::optional<std::int64_t> AutoBatcher::plan_due_batches(std::int64_t now) {
  std::map<std::string, std::vector<BatchWait>> by_printer;  // oldest first
  for (auto& wait : builds_.store().waiting_prints()) by_printer[wait.printer].push_back(wait);
  std::optional<std::int64_t> next_due;
  for (const auto& [printer, waits] : by_printer) {
    const auto window = window_ms(printer);
    if (!window) continue;  // no longer configured: they wait for the printer to come back
    const std::int64_t due = waits.front().waiting_since_ms + *window;
    if (due > now) {
      next_due = std::min(next_due.value_or(due), due);
      continue;
    }
    // A job removed or run again meanwhile has nothing to print: it leaves the batch.
    std::vector<std::string> members;
    for (const auto& wait : waits) {
      const auto job = jobs_.get(wait.job_id);
      if (job && job->state == JobState::succeeded) {
        members.push_back(wait.job_id);
      } else {
        builds_.store().drop_batch_wait(wait.job_id);
        log_job_event("info", wait.job_id, "batch_wait_dropped", {{"printer", printer}});
      }
    }
    if (members.empty()) continue;
    if (const auto build = builds_.queue_batch(members, printer, std::nullopt)) {
      for (const auto& id : build->request.jobs) jobs_.invalidate(id);
    }
  }
  return next_due;
}

void AutoBatcher::settle(const std::string& build_id, const std::string& printer, bool& unsettled) {
  const auto build = builds_.get(build_id);
  if (!build || build->state == JobState::failed || build->state == JobState::canceled) {
    // Removed, failed or canceled: nothing to print; its members' documents show the build.
    builds_.store().settle_batch(build_id);
    log_job_event("warning", build_id, "batch_not_printed",
                  {{"state", build ? std::string(api::to_string(build->state)) : "removed"}});
    return;
  }
  if (build->state != JobState::succeeded) {
    unsettled = true;  // queued or being planned
    return;
  }
  const auto members = builds_.store().batch_members(build_id);
  const bool placed_any = build->report.contains("parts") && !build->report["parts"].empty();
  // What did not fit goes into the batch's next build, stored before this one is spooled: a
  // crash in between finds the left-over waits pointing there, not here, and plans it once.
  std::vector<std::string> left_over;
  for (const auto& id : build->left_over_jobs) {
    if (std::find(members.begin(), members.end(), id) != members.end()) left_over.push_back(id);
  }
  if (placed_any && !left_over.empty() && builds_.queue_batch(left_over, printer, build_id)) {
    unsettled = true;
  }
  if (!placed_any) {
    builds_.store().settle_batch(build_id);
    log_job_event("warning", build_id, "batch_not_printed", {{"state", "no part placed"}});
    return;
  }
  // An entry of this build means it was spooled (the crash came before the mark): not again.
  if (!jobs_.printing().newest_entry(build_id)) {
    try {
      builds_.print(build_id, printer);
    } catch (const ServiceError& e) {
      log_job_event("warning", build_id, "batch_spool_retry", {{"reason", e.what()}});
      unsettled = true;
      return;
    }
  }
  builds_.store().settle_batch(build_id);
  for (const auto& id : members) jobs_.invalidate(id);
  for (const auto& id : left_over) jobs_.invalidate(id);
}

bool AutoBatcher::settle_batches() {
  bool unsettled = false;
  for (const auto& [build_id, printer] : builds_.store().unsettled_batches()) {
    try {
      settle(build_id, printer, unsettled);
    } catch (const std::exception& e) {
      log_job_event("warning", build_id, "batch_settle_failed", {{"reason", e.what()}});
      unsettled = true;
    }
  }
  return unsettled;
}

void AutoBatcher::run(const std::stop_token& stop) {
  while (!stop.stop_requested()) {
    std::uint64_t seen = 0;
    {
      std::lock_guard lock(mutex_);
      seen = changes_;
    }
    std::optional<std::int64_t> next_due;
    bool unsettled = false;
    try {
      // On a shared store one node runs the rounds; the others look again shortly, to take
      // over when it is gone.
      if (builds_.store().lead_batching()) {
        next_due = plan_due_batches(now_ms());
        unsettled = settle_batches();
      }
    } catch (const std::exception& e) {
      // The store's disk full, say: the waits are stored, so try again shortly.
      log_line("warning", std::string("auto-batching: ") + e.what());
      unsettled = true;
    }
    auto wait = std::chrono::milliseconds(std::chrono::hours(24));
    if (next_due) wait = std::chrono::milliseconds(std::max<std::int64_t>(*next_due - now_ms(), 1));
    if (builds_.store().shared()) wait = std::min(wait, kSharedPoll);
    if (unsettled) wait = std::min(wait, kSettlePoll);
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, stop, wait, [this, seen] { return changes_ != seen; });
  }
}

}  // namespace countershade::server
