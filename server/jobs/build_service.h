#pragma once
// The build service: finished jobs packed into one build of its printer's profile and printed as
// one (issue 14), independent of HTTP like the job service (it refuses with a ServiceError naming
// the field).
//
// One build is one print. When the jobs need more than one build, the build holds what fits in
// the first and lists the jobs left over, for the client to plan another.
//
// Durable like jobs: a build is stored (build_store.h) before it is acknowledged; a build left
// running by a kill -9 is planned again at the next start; its files (builds/<id>/result.wrl,
// top.png, front.png, report.json) are written into the run's attempt folder
// (builds/<id>/attempt-<n>/, attempt_dirs.h) under temporary names, report.json last, and
// renamed into builds/<id>/ by the fenced commit that ends the run; a failed or stopped run
// leaves none. Builds run on their own queue of one worker
// (the JobQueue class the jobs run on, not the jobs' instance: one queue runs one kind of work),
// at the jobs' nice value, so a planning never holds up the uploads' queue slots.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "api/build.h"
#include "server/config.h"
#include "server/jobs/build_store.h"
#include "server/jobs/event_source.h"
#include "server/jobs/job_engine.h"
#include "server/jobs/job_queue.h"
#include "server/jobs/job_service.h"
#include "server/jobs/service_error.h"
#include "server/jobs/store_event_relay.h"

namespace countershade::server {

class BuildService final : public EventSource {
 public:
  BuildService(const ServerConfig& config, JobEngine& engine, JobService& jobs);
  ~BuildService() override;
  BuildService(const BuildService&) = delete;
  BuildService& operator=(const BuildService&) = delete;

  /// Recovers (running builds are queued again, or canceled when that was asked) and starts
  /// the worker. After the job service's start: the spooler must run.
  void start();
  /// Running builds stop and go back to queued for the next start.
  void stop();

  /// Checks and stores the build, then queues it. Throws ServiceError: not_found or gone (a job
  /// id, field "jobs[i]"), wrong_state (a job not succeeded, "jobs[i]"), part_too_large
  /// ("jobs[i]"), unknown_printer ("printer"), queue_full.
  api::Build create(const api::BuildRequest& request);
  /// With live stage and progress, and the newest spool entry.
  std::optional<api::Build> get(const std::string& id);
  /// get(), or not_found, or gone for a removed build.
  api::Build require(const std::string& id);
  /// Newest first.
  std::vector<api::Build> list(int limit);
  /// A queued build is canceled at once, a running one asked to stop (its document returned);
  /// a finished one removed with its files (nullopt). Throws not_found, or wrong_state for a
  /// build whose print is still in the spool.
  std::optional<api::Build> cancel_or_remove(const std::string& id);
  /// result.wrl, report.json, top.png or front.png of a succeeded build; throws not_found or
  /// wrong_state.
  std::filesystem::path result_file(const std::string& id, const std::string& name);
  struct PrintOutcome {
    printer::SpoolEntry entry;
    bool already_spooled = false;  // an unfinished entry of this build on this printer existed
  };
  /// One spool entry for the whole build, to `printer` or else the build's own. Throws
  /// not_found, wrong_state (not succeeded), bad_params ("printer": none given nor requested),
  /// unknown_printer, spool_unavailable.
  PrintOutcome print(const std::string& id, const std::optional<std::string>& printer);
  /// Auto-batching (auto_batcher.h): stores a queued build of `jobs` for `printer` (default gap
  /// and turns) as a batch build, its members' waits pointing to it, in one transaction, and
  /// queues it. Only the jobs whose waits still point to `from_build` (nullopt: waiting) join
  /// (BuildStore::insert_batch); nullopt when none is left. Not bounded by the queue's
  /// capacity: the prints were accepted already.
  std::optional<api::Build> queue_batch(const std::vector<std::string>& jobs,
                                        const std::string& printer,
                                        const std::optional<std::string>& from_build);
  /// The store, for the batch tables it holds beside the builds. A worker node has none: it
  /// runs no builds and answers no build route, so asking for it there is a bug (logic_error).
  BuildStore& store();

  EventHub& events() override { return jobs_.events(); }
  std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) override {
    return store().events_after(id, after);
  }
  std::optional<bool> finished(const std::string& id) override;

 private:
  struct Live {
    std::optional<Stage> stage;
    double progress = 0;
    std::uint64_t state_event = 0;
    std::uint32_t progress_index = 0;
    double last_published = -1;
    std::int64_t attempt = 0;  // its run's fencing number
    bool lost = false;         // shared store: another node runs it now (check_remote)
    std::chrono::steady_clock::time_point cancel_checked{};  // shared store: row last read
  };

  /// 410 for a removed build (its tombstone), 404 for one never known.
  ServiceError missing(const std::string& id);
  /// The parts of a request: each job's result.ply, the job named by its field on a refusal.
  std::vector<BuildPlanRequest::Part> parts_of(const api::BuildRequest& request, bool check_sizes);
  /// The build's printer's profile (printer_profiles.h): its request's printer, else the first.
  const PrinterProfile& printer_of(const api::BuildRequest& request) const;
  void run_build(const std::string& id, std::stop_token stop);
  /// Attempt `attempt` of the build: its files are written to its attempt folder and promoted
  /// into the build's by the commit that ends the run (attempt_dirs.h).
  std::optional<api::JobEvent> plan(const api::Build& build, std::int64_t attempt,
                                    std::stop_token stop);
  /// A run that threw: back to queued (a shutdown's stop), canceled (the user's), or failed;
  /// nothing when the run was lost to another node.
  std::optional<api::JobEvent> record_unsucceeded(const std::string& id, std::int64_t attempt,
                                                  std::exception_ptr error);
  /// A worker's state change, retried while the store's disk is full (durable_commit.h).
  std::optional<api::JobEvent> transition_durably(const std::string& id,
                                                  std::initializer_list<api::JobState> from,
                                                  const BuildTransition& change);
  /// The end of the run of `attempt`, fenced (BuildStore::end_attempt), retried the same way.
  std::optional<api::JobEvent> end_durably(const std::string& id, std::int64_t attempt,
                                           const BuildTransition& change,
                                           const std::function<void()>& while_locked = {});
  void on_progress(const std::string& id, Stage stage, double fraction);
  /// Builds left running by a crash (on a shared store: by a node that is gone) go back to
  /// queued, or canceled when that was asked.
  void recover_abandoned(const std::vector<std::string>& abandoned);
  /// Shared store, every 2 s: what a node that died left (its running builds, the queued ones
  /// only its queue held) is taken up by the live nodes, the first to start one running it.
  void sweep_loop(const std::stop_token& stop);
  /// Shared store, at most every 500 ms of a planning: a cancel asked at another node (read
  /// from the row) stops it as canceled; a run this node no longer holds (a lost connection
  /// dropped its lock and another node took the build) stops it as lost.
  void check_remote(const std::string& id);
  /// Shared store: another node's progress event, to this node's streams and get().
  void on_remote_progress(const api::JobEvent& event);
  /// Shared store: another node's build event, to this node's streams that follow the build.
  void on_store_event(const std::string& id);
  void publish(const std::optional<api::JobEvent>& event);
  std::filesystem::path build_dir(const std::string& id) const;

  const ServerConfig& config_;
  JobEngine& engine_;
  JobService& jobs_;
  std::unique_ptr<BuildStore> store_;  // none on a worker node
  std::mutex live_mutex_;
  std::map<std::string, Live> live_;
  std::set<std::string> user_canceled_;  // running here, and canceled by a user
  // Shared store: the stage and progress of builds another node plans, from its NOTIFYs.
  std::map<std::string, std::pair<std::string, double>> remote_progress_;
  std::unique_ptr<StoreEventRelay> relay_;  // shared store only
  std::jthread sweeper_;                    // shared store only
  JobQueue queue_;                          // last: its worker uses everything above
};

}  // namespace countershade::server
