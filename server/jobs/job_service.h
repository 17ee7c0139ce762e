#pragma once
// The job service: what the HTTP layer asks for, independent of HTTP (it refuses with a
// ServiceError; server/http/error_mapping.h gives each its answer). Owns the store, the
// queue, the event hub and the print service; runs jobs on the queue's workers through the
// JobEngine, and hands a job whose params ask for it ("print": {"printer": NAME}) to the
// spooler once it has succeeded; a print the spool cannot take then waits and is tried again
// with backoff (auto_print_retries.h).
//
// Data dir layout: countershade.db (jobs, and the spooler's tables), uploads/ (bodies being
// received, removed at start), jobs/<id>/input.<format> (or a bundle's input/ and input.main:
// job_input.h) and result.wrl, .ply, .3mf, .obj, report.json once the job succeeded; builds/<id>/
// belongs to the build service (build_service.h). A removed job's folder goes after its row, so a
// folder whose job has a tombstone is a removal a crash cut short, finished at the next start.
//
// With a store shared by nodes (PostgreSQL, issue 17) jobs do not go through the in-process
// queue: a worker node (role worker or all) claims them from the store (store_worker.h), every
// node follows the events other nodes write (store_event_relay.h), and the data dir is shared
// (each node receives uploads in uploads/<host>/; a job's folder is written by the attempt
// that holds it). A node's start then recovers nothing itself: a job left running by a node
// that died goes back to queued when its lease runs out.

#include <atomic>
#include <condition_variable>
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

#include "api/job.h"
#include "api/job_list.h"
#include "server/config.h"
#include "server/jobs/auto_print_retries.h"
#include "server/jobs/event_hub.h"
#include "server/jobs/event_source.h"
#include "server/jobs/job_engine.h"
#include "server/jobs/job_failure.h"
#include "server/jobs/job_queue.h"
#include "server/jobs/job_store.h"
#include "server/jobs/metrics.h"
#include "server/jobs/pg_job_store.h"
#include "server/jobs/print_service.h"
#include "server/jobs/retention.h"
#include "server/jobs/service_error.h"
#include "server/jobs/store_event_relay.h"
#include "server/jobs/store_worker.h"

namespace countershade::server {

/// A received upload, fsynced, in uploads/: one file (a mesh, or a ZIP of a bundle), or several
/// files of one multipart request in a folder.
struct UploadedFile {
  struct Part {
    std::string name;  // sanitised base name, unique in the upload
    std::uint64_t size_bytes = 0;
    std::string sha256;
  };
  std::string job_id;
  std::filesystem::path path;       // the file; for several files, their folder
  std::string filename;             // the one file's sanitised base name ("" for several)
  std::uint64_t size_bytes = 0;     // of every file
  std::string sha256;               // of the one file ("" for several: the main one's counts)
  std::vector<Part> files;          // several files: each, in the folder `path`; else empty
  std::optional<std::string> main;  // the client's `main` field: which file is the mesh
  bool zip_type = false;            // sent as application/zip
};

class JobService final : public EventSource {
 public:
  JobService(const ServerConfig& config, JobEngine& engine, Metrics& metrics);
  ~JobService() override;
  JobService(const JobService&) = delete;
  JobService& operator=(const JobService&) = delete;

  /// Starts the spooler, re-queues jobs a previous run left running, queues the queued ones,
  /// spools succeeded jobs whose print request a crash kept from the spool, starts the workers.
  void start();
  /// Stops the running jobs (they go back to queued) and waits for the workers, then stops the
  /// spooler (sends in progress stay pending for the next start).
  void stop();

  /// Throws ServiceError insufficient_space when an upload of this size would leave less than
  /// free_space_reserve_bytes free on the data dir's file system (never when that is 0).
  void require_space(std::uint64_t upload_bytes) const;
  /// A queue slot for an upload about to be read; nullopt when full (with a shared store, also
  /// when the store holds queue_capacity queued jobs).
  std::optional<JobQueue::Reservation> reserve();
  /// The params as applied, with the print request if any; throws ServiceError bad_params or
  /// unknown_printer naming the field ("print.printer" for a printer that is not configured).
  nlohmann::json check_params(const nlohmann::json& request);
  std::filesystem::path upload_path(const std::string& job_id) const;
  /// Recognises and probes the upload, verifies the checksum, stores the job durably and
  /// queues it. Throws ServiceError (bad_params, unknown_printer, unsupported_format,
  /// unreadable_mesh, checksum_mismatch); removes the upload on any failure.
  api::Job create(const UploadedFile& upload, const nlohmann::json& request_params,
                  const std::optional<std::string>& expected_sha256,
                  JobQueue::Reservation reservation);

  /// With live stage, progress and queue position.
  std::optional<api::Job> get(const std::string& id);
  /// The JSON document of get(id), served from memory for finished jobs (status polling is
  /// the hot path: no SQLite read and no JSON parse per request).
  std::optional<std::string> job_document(const std::string& id);
  api::JobListPage list(std::optional<api::JobState> state, std::optional<std::string> cursor,
                        int limit);
  /// Cancels a queued job at once, or asks a running one to stop; never removes anything.
  /// Throws ServiceError not_found, gone or already_finished.
  api::Job cancel(const std::string& id);
  /// DELETE: a queued or running job is canceled (its document returned), a finished one
  /// removed (nullopt). Throws ServiceError not_found, gone, or wrong_state (a finished job
  /// still waiting to print).
  std::optional<api::Job> cancel_or_remove(const std::string& id);
  /// Removes finished jobs as the retention settings say, as of `now_ms`; returns how many.
  /// Runs every retention_interval on its own thread, and once at start.
  std::size_t apply_retention(std::int64_t now_ms);
  /// The error for an id that names no job: gone when it has a tombstone, else not_found.
  ServiceError missing(const std::string& id);
  /// A result file of a succeeded job (result.wrl, .ply, .3mf, .obj, report.json); throws
  /// ServiceError not_found (unknown) or wrong_state (not succeeded).
  std::filesystem::path result_file(const std::string& id, const std::string& name);
  /// The engine jobs run on; previews render through it too (preview_service.h).
  JobEngine& engine() { return engine_; }

  /// Spools a succeeded job to a printer (POST /api/v1/jobs/{id}/print). Throws ServiceError
  /// not_found (unknown job), wrong_state (not succeeded), unknown_printer, spool_unavailable.
  /// To a printer with auto-batching on, the print is not spooled: it waits for the printer's
  /// batch (auto_batcher.h) and `batch` says so.
  struct PrintOutcome {
    printer::SpoolEntry entry;
    bool already_spooled = false;  // an unfinished entry of this job on this printer existed
    std::optional<api::AutoBatch> batch{};
  };
  PrintOutcome print(const std::string& id, const std::string& printer);
  /// Auto-batching's side (auto_batcher.h), set before start(): `enqueue` records a succeeded
  /// job's print as waiting for the printer's batch and returns the wait, or nullopt when the
  /// printer does not batch (`renew`: a print by hand, which may print the job again); `find`
  /// is a job's newest batched print, for its document; `holds`: the job's print waits for a
  /// batch, or is in a batch build not yet spooled (the job is waiting to print).
  struct AutoBatchHooks {
    std::function<std::optional<api::AutoBatch>(const std::string& job_id,
                                                const std::string& printer, bool renew)>
        enqueue;
    std::function<std::optional<api::AutoBatch>(const std::string& job_id)> find;
    std::function<bool(const std::string& job_id)> holds;
  };
  void set_auto_batch(AutoBatchHooks hooks) { auto_batch_ = std::move(hooks); }
  /// Drops the cached copies of a job; called after every change of its row, and by the
  /// auto-batcher after a change of the job's batch (made outside this service).
  void invalidate(const std::string& id);
  /// The job's cached document is stale (a change made outside this service: its batch).
  PrintService& printing() { return printing_; }
  /// The job succeeded and asked for a print that is not spooled yet (being spooled, or
  /// waiting to be tried again): an auto_print event will say when it is.
  bool auto_print_pending(const std::string& id) override { return store_->print_unspooled(id); }
  /// The wait of the job's auto-print as an auto_print event, when the spool could not take
  /// the print and it waits to be tried again.
  std::optional<api::JobEvent> auto_print_wait_event(const std::string& id) override;

  std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) override {
    return store_->events_after(id, after);
  }
  std::optional<bool> finished(const std::string& id) override {
    const auto job = get(id);
    if (!job) return std::nullopt;
    return api::is_terminal(job->state);
  }
  EventHub& events() override { return hub_; }
  Gauges gauges();
  /// Why the job store cannot be reached now (GET /healthz answers 503), nullopt when it can.
  std::optional<std::string> store_unreachable_reason() { return store_->unreachable_reason(); }

  /// Every printer profile this server knows (printer_profiles.h), and the one a job that
  /// names neither a printer_model nor a printer is prepared for.
  std::vector<PrinterProfile> printer_profiles() const;
  const PrinterProfile& default_printer_profile() const;

 private:
  /// What the engine runs: the params with the printer's calibrated radius and its profile
  /// filled in (printer_radius.h, printer_profiles.h). Throws ParamError("printer_model").
  nlohmann::json engine_params(nlohmann::json params,
                               const std::optional<PrintRequest>& print) const;
  struct Live {
    std::optional<Stage> stage;  // none before the engine reports its first
    double progress = 0;
    std::uint64_t state_event = 0;
    std::uint32_t progress_index = 0;
    double last_published = -1;
    std::int64_t stage_started_ms = 0;
  };

  /// Recognises the upload's format, moves it into the job's folder as its input (durably)
  /// and reads its header into `job`.
  void store_input(const UploadedFile& upload, const std::filesystem::path& dir, api::Job& job);
  /// A ZIP upload: checked, unpacked into the job's folder as its input (job_input.h), its main
  /// file's format into `job`; returns the main file. Throws the refusals of zip_upload.h.
  std::filesystem::path store_zip_input(const UploadedFile& upload,
                                        const std::filesystem::path& dir, api::Job& job);
  /// Commits the new job; throws ServiceError insufficient_space when the store's disk is full.
  api::JobEvent insert_job(const api::Job& job, const nlohmann::json& engine_request,
                           const std::optional<PrintRequest>& print);
  /// Removes a finished job that waits for no print: row (leaving a tombstone), then files;
  /// logs it. False when it is not (or no longer) removable. Callers hold removal_mutex_.
  bool remove_finished(const std::string& id, RemovalReason reason);
  /// A print the job requested is not spooled yet, or a spool entry of the job is not final.
  bool waiting_to_print(const std::string& id, bool print_unspooled) const;
  void retention_loop(const std::stop_token& stop);
  /// This node's worker loop and event relay on a shared store, as its role says.
  void start_shared_store();
  /// Runs a job this node's store worker claimed, writing into out_dir.
  AttemptResult run_attempt(const Claim& claim, const std::filesystem::path& out_dir,
                            std::stop_token stop);
  /// A state event this node's store worker committed; a success may start the job's print.
  void on_worker_event(const api::JobEvent& event);
  /// A notification of the shared store: a state event another node (or this one) appended,
  /// or a progress event of a job another node runs. Streams here get it.
  void on_store_notification(const pg::Notification& notification);
  void on_store_event(const std::string& id);
  void on_remote_progress(const api::JobEvent& event);
  /// The engine's run control for a job's run: its stop, threads and progress events.
  RunControl run_control(const std::string& id, std::stop_token stop);
  /// Cancels a job of a shared store: at once when still queued, else by the row's flag,
  /// which the running worker sees at its next heartbeat.
  api::Job cancel_shared(const std::string& id);
  /// A queued job's run, in steps: start_run marks it running, run_engine runs the pipeline
  /// and records how it ended, end_run drops its live state.
  void run_job(const std::string& id, std::stop_token stop);
  /// Returns when the run started (ms since the epoch).
  std::int64_t start_run(const api::Job& job);
  std::optional<api::JobEvent> run_engine(const api::Job& job, std::stop_token stop,
                                          std::int64_t started_ms);
  /// A running job's state change, retried while the store's disk is full (a job must never
  /// be left "running" with no worker, nor "queued" out of the queue); gives up, throwing, only
  /// when the server stops, and the next start recovers the job from the state it is in.
  std::optional<api::JobEvent> transition_durably(const std::string& id,
                                                  std::initializer_list<api::JobState> from,
                                                  const Transition& change);
  /// A run that threw: back to queued (a shutdown's stop), canceled (the user's), or failed.
  std::optional<api::JobEvent> record_unsucceeded(const std::string& id, const JobFailure& failure);
  void end_run(const std::string& id);
  /// Spools a succeeded job's print request; when the spool cannot take it, the print waits
  /// in auto_print_retries_ to be tried again.
  void start_auto_print(const std::string& id, const std::string& printer);
  /// One attempt: spools the print and records the entry. Returns the reason it could not
  /// (for clients: no server paths), nullopt when spooled or when the job is gone.
  std::optional<std::string> auto_print(const std::string& id, const std::string& printer);
  /// auto_print with auto_print_mutex_ held.
  std::optional<std::string> auto_print_locked(const std::string& id, const std::string& printer);
  /// After an auto-print's wait changed: the job's documents are stale, its event streams get
  /// an auto_print event (the wait, or null once spooled), and the log a line.
  void on_auto_print_change(const std::string& id, const std::optional<api::AutoPrintRetry>& retry);
  api::JobEvent auto_print_event(const std::string& id,
                                 const std::optional<api::AutoPrintRetry>& retry);
  /// The downloads and the newest spool entry of a succeeded job, into its document.
  void add_spool_entry(api::Job& job) const;
  void on_progress(const std::string& id, Stage stage, double fraction);
  void finish_stage(Live& live);
  void publish(const std::optional<api::JobEvent>& event);
  std::filesystem::path job_dir(const std::string& id) const;

  const ServerConfig& config_;
  JobEngine& engine_;
  Metrics& metrics_;
  std::unique_ptr<JobStore> store_;  // SQLite or PostgreSQL, as config.store says
  PgJobStore* shared_store_;         // the same store when it is PostgreSQL's, else null
  std::filesystem::path uploads_dir_;
  EventHub hub_;
  std::mutex live_mutex_;
  std::map<std::string, Live> live_;
  // Jobs other nodes run, as their last progress event says (shared store): stage, fraction.
  std::map<std::string, std::pair<std::string, double>> remote_progress_;
  std::set<std::string> user_canceled_;
  // Rows as last read, and finished jobs' documents. All changes go through this service, so
  // invalidate() keeps them exact; the generation keeps a read racing a change out.
  std::mutex cache_mutex_;
  std::uint64_t cache_generation_ = 0;
  std::map<std::string, api::Job> job_cache_;
  std::map<std::string, std::shared_ptr<const std::string>> document_cache_;
  PrintService printing_;
  // One auto-print attempt at a time: its look for an entry, submit and record are one step.
  std::mutex auto_print_mutex_;
  AutoPrintRetries auto_print_retries_;
  AutoBatchHooks auto_batch_;
  std::atomic<std::uint32_t> auto_print_events_ = 0;  // k of the auto_print events' "N.k"
  // One removal at a time: a DELETE and a retention sweep never race on a job's folder.
  std::mutex removal_mutex_;
  JobQueue queue_;  // its workers use everything above; none with a shared store
  std::unique_ptr<StoreWorker> store_worker_;  // a shared store's worker node
  std::unique_ptr<StoreEventRelay> relay_;     // a shared store's events from other nodes
  std::mutex retention_mutex_;
  std::condition_variable_any retention_wake_;
  std::jthread retention_thread_;  // last: it uses everything above
};

}  // namespace countershade::server
