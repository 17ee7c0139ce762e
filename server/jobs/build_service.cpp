#include "server/jobs/build_service.h"

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <system_error>

#include "engine/base/atomic_file.h"
#include "server/jobs/attempt_dirs.h"
#include "server/jobs/client_paths.h"
#include "server/jobs/durable_commit.h"
#include "server/jobs/job_failure.h"
#include "server/jobs/job_id.h"
#include "server/jobs/job_store.h"
#include "server/jobs/open_build_store.h"
#include "server/jobs/pg_build_store.h"
#include "server/jobs/printer_profiles.h"
#include "server/log.h"

namespace countershade::server {
namespace {

using api::JobState;

/// A planning that did not succeed keeps no file: half a build is no build.
void remove_outputs(const std::filesystem::path& dir) {
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

ServiceError for_field(const ServiceError& error, const std::string& field) {
  return ServiceError(error.code(), error.what(), field);
}

/// The API's turns as the packer's (free: the packer's default step, 15 degrees).
PackOptions::Rotation pack_rotation(api::BuildRotation rotation) {
  switch (rotation) {
    case api::BuildRotation::quarter:
      return PackOptions::Rotation::quarter;
    case api::BuildRotation::free:
      return PackOptions::Rotation::free;
    case api::BuildRotation::none:
      break;
  }
  return PackOptions::Rotation::none;
}

}  // namespace

BuildService::BuildService(const ServerConfig& config, JobEngine& engine, JobService& jobs)
    : config_(config),
      engine_(engine),
      jobs_(jobs),
      // A worker node runs no builds: no connections it would never use.
      store_(config.role == ServerRole::worker ? nullptr
                                               : open_build_store(config.store, config.data_dir)),
      // One worker: a planning holds every part's mesh in memory, so builds go one at a time.
      queue_(
          config.queue_capacity, 1,
          [this](const std::string& id, std::stop_token stop) { run_build(id, std::move(stop)); },
          config.worker_nice) {}

BuildService::~BuildService() {
  stop();
}

BuildStore& BuildService::store() {
  if (!store_) throw std::logic_error("a worker node has no build store");
  return *store_;
}

std::filesystem::path BuildService::build_dir(const std::string& id) const {
  return config_.data_dir / "builds" / id;
}

void BuildService::start() {
  std::filesystem::create_directories(config_.data_dir / "builds");
  // Builds left running by a crash: on a shared store only those no live node plans.
  const auto abandoned = store().abandoned_running();
  // A kill -9 while a build's file was written leaves its temporary; no writer of ours runs
  // yet. On a shared store another node may be writing into a build's folder that is queued
  // or running: only the finished and the abandoned are cleaned (a planning clears its
  // folder first anyway).
  for (const auto& dir : std::filesystem::directory_iterator(config_.data_dir / "builds")) {
    const auto id = dir.path().filename().string();
    const auto build = store().find(id);
    if (!build) {
      std::filesystem::remove_all(dir.path());  // a removal a crash cut between row and files
    } else if (dir.is_directory() && (!store().shared() || api::is_terminal(build->state) ||
                                      std::ranges::find(abandoned, id) != abandoned.end())) {
      remove_stale_temporaries(dir.path());
      // A finished build's attempt folders: those of a late run whose node died.
      if (api::is_terminal(build->state)) remove_earlier_attempts(dir.path(), {});
    }
  }
  recover_abandoned(abandoned);
  // On a shared store every node queues them: the first to start one runs it.
  for (auto& id : store().ids_in_state(JobState::queued)) queue_.submit_recovered(std::move(id));
  if (store().shared() && !relay_) {
    relay_ = std::make_unique<StoreEventRelay>(
        config_.store,
        [this](const pg::Notification& notification) {
          if (notification.channel == kBuildProgressChannel) {
            on_remote_progress(nlohmann::json::parse(notification.payload).get<api::JobEvent>());
          } else {
            on_store_event(notification.payload);
          }
        },
        std::vector<std::string>{std::string(kBuildEventsChannel),
                                 std::string(kBuildProgressChannel)});
    sweeper_ = std::jthread([this](const std::stop_token& stop) { sweep_loop(stop); });
  }
}

void BuildService::recover_abandoned(const std::vector<std::string>& abandoned) {
  for (const auto& id : abandoned) {
    const auto build = store().find(id);
    if (build && build->cancel_requested) {
      publish(
          store().transition(id, {JobState::running}, {.to = JobState::canceled, .finish = true}));
    } else {
      remove_outputs(build_dir(id));
      publish(store().transition(id, {JobState::running}, {.to = JobState::queued}));
      log_job_event("info", id, "build_requeued", {{"reason", "restart"}});
    }
  }
}

void BuildService::sweep_loop(const std::stop_token& stop) {
  std::mutex mutex;
  std::condition_variable_any wake;
  std::unique_lock lock(mutex);
  while (!stop.stop_requested()) {
    wake.wait_for(lock, stop, std::chrono::seconds(2), [] { return false; });
    if (stop.stop_requested()) return;
    try {
      recover_abandoned(store().abandoned_running());
      for (auto& id : store().ids_in_state(JobState::queued)) {
        if (!queue_.position(id)) queue_.submit_recovered(std::move(id));
      }
    } catch (const std::exception& e) {
      log_line("warning", std::string("build sweep: ") + e.what());
    }
  }
}

void BuildService::on_store_event(const std::string& id) {
  {
    // A new state ends the progress of the one before.
    std::lock_guard lock(live_mutex_);
    remote_progress_.erase(id);
  }
  // Streams skip the ids they have sent, so the whole history is safe to hand over; it is
  // read only when a stream here follows the build.
  if (!events().has_listeners(id)) return;
  for (const auto& event : store().events_after(id, 0)) events().publish(event);
}

void BuildService::on_remote_progress(const api::JobEvent& event) {
  {
    std::lock_guard lock(live_mutex_);
    if (live_.contains(event.job_id)) return;  // planned here: published already
    remote_progress_[event.job_id] = {event.stage, event.progress};
  }
  events().publish(event);
}

void BuildService::check_remote(const std::string& id) {
  const auto now = std::chrono::steady_clock::now();
  std::int64_t attempt = 0;
  {
    std::lock_guard lock(live_mutex_);
    auto& live = live_[id];
    if (user_canceled_.contains(id) || live.lost ||
        now - live.cancel_checked < std::chrono::milliseconds(500)) {
      return;
    }
    live.cancel_checked = now;
    attempt = live.attempt;
  }
  std::optional<api::Build> build;
  try {
    if (!store().holds_run(id, attempt)) {
      {
        std::lock_guard lock(live_mutex_);
        live_[id].lost = true;
      }
      queue_.request_stop(id);
      log_job_event("warning", id, "build_run_lost",
                    {{"attempt", std::to_string(attempt)}, {"reason", "another node runs it"}});
      return;
    }
    build = store().find(id);
  } catch (const std::exception& e) {
    // The store out of reach: the planning goes on (its commit is fenced) and asks again.
    log_job_event("warning", id, "build_check_failed", {{"error", e.what()}});
    return;
  }
  if (!build || !build->cancel_requested) return;
  {
    std::lock_guard lock(live_mutex_);
    user_canceled_.insert(id);
  }
  queue_.request_stop(id);
  log_job_event("info", id, "build_cancel_requested", {{"at", "another node"}});
}

void BuildService::stop() {
  if (sweeper_.joinable()) {
    sweeper_.request_stop();
    sweeper_.join();
  }
  if (relay_) relay_->stop();
  queue_.stop();
}

ServiceError BuildService::missing(const std::string& id) {
  if (const auto tombstone = store().tombstone(id)) return gone_error("build", id, *tombstone);
  return ServiceError(ServiceErrorCode::not_found, "no build " + id);
}

const PrinterProfile& BuildService::printer_of(const api::BuildRequest& request) const {
  return profile_for_printer(jobs_.printing().printers(), request.printer);
}

std::vector<BuildPlanRequest::Part> BuildService::parts_of(const api::BuildRequest& request,
                                                           bool check_sizes) {
  std::vector<BuildPlanRequest::Part> parts;
  for (std::size_t i = 0; i < request.jobs.size(); ++i) {
    const std::string& id = request.jobs[i];
    const std::string field = "jobs[" + std::to_string(i) + "]";
    const auto job = jobs_.get(id);
    if (!job) throw for_field(jobs_.missing(id), field);
    if (job->state != JobState::succeeded) {
      throw ServiceError(ServiceErrorCode::wrong_state,
                         "job " + id + " is " + std::string(api::to_string(job->state)) +
                             "; only succeeded jobs can be packed into a build",
                         field);
    }
    if (check_sizes) {
      const auto& size = job->report.at("estimate").at("size_mm");
      try {
        check_build_part(id, size.at("x").get<double>(), size.at("y").get<double>(),
                         size.at("z").get<double>(), request.gap_mm, pack_rotation(request.rotate),
                         printer_of(request));
      } catch (const PartTooLarge& e) {
        throw ServiceError(ServiceErrorCode::part_too_large, e.what(), field);
      }
    }
    parts.push_back({id, jobs_.result_file(id, "result.ply")});
  }
  return parts;
}

api::Build BuildService::create(const api::BuildRequest& request) {
  if (request.printer) jobs_.printing().require_printer(*request.printer, "printer");
  (void)parts_of(request, true);
  auto reservation = queue_.try_reserve();
  if (!reservation) {
    throw ServiceError(ServiceErrorCode::queue_full, "the build queue is full; retry later");
  }
  api::Build build;
  build.id = new_job_id();
  build.request = request;
  build.created_at_ms = now_ms();
  const auto event = insert_or_refuse([&] { return store().insert(build); });
  queue_.submit(std::move(*reservation), build.id);
  log_job_event("info", build.id, "build_accepted",
                {{"jobs", std::to_string(request.jobs.size())}});
  publish(event);
  return get(build.id).value_or(build);
}

std::optional<api::Build> BuildService::queue_batch(const std::vector<std::string>& jobs,
                                                    const std::string& printer,
                                                    const std::optional<std::string>& from_build) {
  api::Build build;
  build.id = new_job_id();
  build.request.jobs = jobs;
  build.request.printer = printer;
  build.created_at_ms = now_ms();
  const auto event = store().insert_batch(build, printer, from_build);
  if (!event) return std::nullopt;  // another node planned them first
  queue_.submit_recovered(build.id);
  log_job_event("info", build.id, "batch_planned",
                {{"printer", printer}, {"jobs", std::to_string(build.request.jobs.size())}});
  publish(event);
  return build;
}

std::optional<api::Build> BuildService::get(const std::string& id) {
  if (!is_valid_job_id(id)) return std::nullopt;
  auto build = store().find(id);
  if (!build) return build;
  if (build->state == JobState::running) {
    std::lock_guard lock(live_mutex_);
    if (const auto it = live_.find(id); it != live_.end()) {
      if (it->second.stage) build->stage = stage_name(*it->second.stage);
      build->progress = it->second.progress;
    } else if (const auto remote = remote_progress_.find(id); remote != remote_progress_.end()) {
      build->stage = remote->second.first;
      build->progress = remote->second.second;
    }
    build->cancel_requested |= user_canceled_.contains(id);
  } else if (build->state == JobState::succeeded) {
    build->progress = 1;
    if (const auto entry = jobs_.printing().newest_entry(id)) {
      build->spool_entry = api::JobSpoolEntry{entry->id, entry->printer, to_api(entry->state)};
    }
  }
  return build;
}

std::vector<api::Build> BuildService::list(int limit) {
  auto builds = store().list(limit);
  for (auto& build : builds) {
    if (build.state == JobState::succeeded) build.progress = 1;
  }
  return builds;
}

std::optional<bool> BuildService::finished(const std::string& id) {
  const auto build = store().find(id);
  if (!build) return std::nullopt;
  return api::is_terminal(build->state);
}

api::Build BuildService::require(const std::string& id) {
  auto build = get(id);
  if (!build) throw missing(id);
  return std::move(*build);
}

std::optional<api::Build> BuildService::cancel_or_remove(const std::string& id) {
  const auto build = get(id);
  if (!build) throw missing(id);
  if (api::is_terminal(build->state)) {
    if (const auto entry = jobs_.printing().newest_entry(id);
        entry && !printer::is_final(entry->state)) {
      throw ServiceError(ServiceErrorCode::wrong_state,
                         "build " + id + " is waiting to print; cancel its spool entry first");
    }
    // Row first, then files: a folder without a row is removed at the next start.
    if (!store().remove(id, "deleted")) throw missing(id);
    remove_outputs(build_dir(id));
    log_job_event("info", id, "build_removed");
    return std::nullopt;
  }
  // Queued here, or not yet started by the node whose queue holds it (a shared store): the
  // change is guarded by the state, so a start racing it either wins or finds it canceled.
  (void)queue_.remove_queued(id);
  if (const auto event =
          store().transition(id, {JobState::queued}, {.to = JobState::canceled, .finish = true})) {
    publish(event);
    log_job_event("info", id, "build_canceled", {{"while", "queued"}});
    return get(id);
  }
  store().set_cancel_requested(id);
  {
    // Planned here: stopped now. Planned by another node: its check of the row stops it.
    std::lock_guard lock(live_mutex_);
    if (live_.contains(id)) user_canceled_.insert(id);
  }
  queue_.request_stop(id);
  log_job_event("info", id, "build_cancel_requested");
  return get(id);
}

std::filesystem::path BuildService::result_file(const std::string& id, const std::string& name) {
  const auto build = get(id);
  if (!build) throw missing(id);
  if (build->state != JobState::succeeded) {
    throw ServiceError(ServiceErrorCode::wrong_state,
                       "build " + id + " is " + std::string(api::to_string(build->state)) +
                           "; its files exist once it has succeeded");
  }
  return build_dir(id) / name;
}

BuildService::PrintOutcome BuildService::print(const std::string& id,
                                               const std::optional<std::string>& printer) {
  const auto build = get(id);
  if (!build) throw missing(id);
  if (build->state != JobState::succeeded) {
    throw ServiceError(ServiceErrorCode::wrong_state,
                       "build " + id + " is " + std::string(api::to_string(build->state)) +
                           "; only a succeeded build can be printed");
  }
  const auto name = printer ? printer : build->request.printer;
  if (!name) {
    throw ServiceError(ServiceErrorCode::bad_params,
                       "the build names no printer: send {\"printer\": NAME}", "printer");
  }
  jobs_.printing().require_printer(*name, "printer");
  if (auto active = jobs_.printing().newest_entry(id, *name);
      active && !printer::is_final(active->state)) {
    return {std::move(*active), true};
  }
  auto entry = jobs_.printing().submit_build(*build, *name, build_dir(id) / "result.wrl");
  store().set_print_entry(id, entry.id);
  log_job_event("info", id, "build_spooled",
                {{"printer", *name}, {"entry", std::to_string(entry.id)}});
  return {std::move(entry), false};
}

void BuildService::run_build(const std::string& id, std::stop_token stop) {
  const auto build = store().find(id);
  if (!build || build->state != JobState::queued) return;
  if (build->cancel_requested) {
    publish(transition_durably(id, {JobState::queued}, {.to = JobState::canceled, .finish = true}));
    return;
  }
  {
    std::lock_guard lock(live_mutex_);
    live_[id] = Live{};
  }
  std::int64_t attempt = 0;
  const auto started = commit_durably(
      id, JobState::running, [this] { return queue_.stopping(); },
      [&]() -> std::optional<api::JobEvent> {
        auto start = store().start(id);
        if (!start) return std::nullopt;
        attempt = start->attempt;
        return std::move(start->event);
      });
  if (!started) {
    // Canceled meanwhile, or started by another node of a shared store.
    std::lock_guard lock(live_mutex_);
    live_.erase(id);
    return;
  }
  {
    std::lock_guard lock(live_mutex_);
    live_[id].attempt = attempt;
  }
  publish(started);
  log_job_event("info", id, "build_started", {{"attempt", std::to_string(attempt)}});
  const auto event = plan(*build, attempt, std::move(stop));
  {
    std::lock_guard lock(live_mutex_);
    live_.erase(id);
    user_canceled_.erase(id);
  }
  publish(event);
}

std::optional<api::JobEvent> BuildService::plan(const api::Build& build, std::int64_t attempt,
                                                std::stop_token stop) {
  const std::string& id = build.id;
  const auto out_dir = attempt_dir(build_dir(id), attempt);
  RunControl control;
  control.stop = std::move(stop);
  control.threads = config_.engine_threads;
  control.on_progress = [this, &id](Stage stage, double fraction) {
    on_progress(id, stage, fraction);
  };
  try {
    BuildPlanRequest request;
    request.parts = parts_of(build.request, false);  // a job removed meanwhile fails the build
    request.gap_mm = build.request.gap_mm;
    request.rotation = pack_rotation(build.request.rotate);
    request.out_dir = out_dir;
    request.printer = printer_of(build.request);
    // What earlier attempts left; a running build has no promoted files yet.
    remove_earlier_attempts(build_dir(id), out_dir);
    std::filesystem::create_directories(out_dir);
    const BuildPlan plan = engine_.plan_build(request, control);
    auto event = end_durably(id, attempt,
                             {.to = JobState::succeeded,
                              .report = plan.report,
                              .left_over_jobs = plan.left_over_jobs,
                              .builds_needed = plan.builds_needed,
                              .finish = true},
                             [&] { promote_attempt(out_dir); });
    if (!event) {
      remove_outputs(out_dir);
      log_job_event(
          "warning", id, "build_commit_refused",
          {{"attempt", std::to_string(attempt)}, {"reason", "a newer attempt holds the build"}});
      return std::nullopt;
    }
    log_job_event("info", id, "build_succeeded",
                  {{"parts", std::to_string(plan.report.at("parts").size())},
                   {"left_over", std::to_string(plan.left_over_jobs.size())}});
    return event;
  } catch (...) {
    // Only this attempt's files: the build's folder may hold a newer attempt's.
    remove_outputs(out_dir);
    return record_unsucceeded(id, attempt, std::current_exception());
  }
}

std::optional<api::JobEvent> BuildService::record_unsucceeded(const std::string& id,
                                                              std::int64_t attempt,
                                                              std::exception_ptr error) {
  auto failure = job_failure_from(std::move(error));
  failure.message = hide_server_paths(std::move(failure.message), {config_.data_dir, "", ""});
  bool user_cancel = false;
  bool lost = false;
  {
    std::lock_guard lock(live_mutex_);
    user_cancel = user_canceled_.contains(id);
    const auto it = live_.find(id);
    lost = it != live_.end() && it->second.lost;
  }
  if (lost) {
    // Another node holds the build's lock: its sweep requeues the build, unless this fenced
    // end does first (the row still naming this attempt); refused otherwise. Either way this
    // node's lock bookkeeping for the run is let go.
    (void)end_durably(id, attempt, {.to = JobState::queued});
    return std::nullopt;
  }
  if (failure.code == FailureCode::canceled && !user_cancel) {
    log_job_event("info", id, "build_requeued", {{"reason", "shutdown"}});
    return end_durably(id, attempt, {.to = JobState::queued});
  }
  if (failure.code == FailureCode::canceled) {
    log_job_event("info", id, "build_canceled", {{"while", "running"}});
    return end_durably(id, attempt, {.to = JobState::canceled, .finish = true});
  }
  log_job_event(
      "warning", id, "build_failed",
      {{"code", std::string(failure_code_name(failure.code))}, {"message", failure.message}});
  return end_durably(id, attempt,
                     {.to = JobState::failed, .error = to_api(failure), .finish = true});
}

std::optional<api::JobEvent> BuildService::end_durably(const std::string& id, std::int64_t attempt,
                                                       const BuildTransition& change,
                                                       const std::function<void()>& while_locked) {
  return commit_durably(
      id, change.to, [this] { return queue_.stopping(); },
      [&] { return store().end_attempt(id, attempt, change, while_locked); });
}

std::optional<api::JobEvent> BuildService::transition_durably(const std::string& id,
                                                              std::initializer_list<JobState> from,
                                                              const BuildTransition& change) {
  return commit_durably(
      id, change.to, [this] { return queue_.stopping(); },
      [&] { return store().transition(id, from, change); });
}

void BuildService::on_progress(const std::string& id, Stage stage, double fraction) {
  if (store().shared()) check_remote(id);
  std::uint64_t state_event = 0;
  std::uint32_t k = 0;
  {
    std::lock_guard lock(live_mutex_);
    auto& live = live_[id];
    const bool new_stage = stage != live.stage;
    if (new_stage) {
      live.stage = stage;
      live.last_published = -1;
    }
    live.progress = fraction;
    // At most one event per 1 % of a stage, plus its start and end.
    if (!new_stage && fraction < 1.0 && fraction - live.last_published < 0.01) return;
    live.last_published = fraction;
    state_event = live.state_event;
    k = ++live.progress_index;
  }
  const auto event =
      api::progress_event(id, state_event, k, std::string(stage_name(stage)), fraction, now_ms());
  events().publish(event);
  if (store().shared()) {
    // Worth a stream's while, never a run's: a store that cannot take it now loses it.
    try {
      store().notify_progress(event);
    } catch (const std::exception&) {
    }
  }
}

void BuildService::publish(const std::optional<api::JobEvent>& event) {
  if (!event) return;
  {
    std::lock_guard lock(live_mutex_);
    if (const auto it = live_.find(event->job_id); it != live_.end()) {
      it->second.state_event = event->id;
      it->second.progress_index = 0;
    }
  }
  events().publish(*event);
}

}  // namespace countershade::server
