#include "server/jobs/job_service.h"

#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <system_error>
#include <thread>
#include <utility>

#include "engine/base/atomic_file.h"
#include "engine/base/backoff.h"
#include "engine/base/errors.h"
#include "server/jobs/bundle_main.h"
#include "server/jobs/client_paths.h"
#include "server/jobs/disk_usage.h"
#include "server/jobs/durable_commit.h"
#include "server/jobs/job_failure.h"
#include "server/jobs/job_id.h"
#include "server/jobs/job_input.h"
#include "server/jobs/open_job_store.h"
#include "server/jobs/pg_spool_store.h"
#include "server/jobs/printer_profiles.h"
#include "server/jobs/printer_radius.h"
#include "server/jobs/result_files.h"
#include "server/jobs/service_error.h"
#include "server/jobs/upload_file.h"
#include "server/jobs/zip_upload.h"
#include "server/log.h"

namespace countershade::server {
namespace {

using api::JobState;

constexpr std::size_t kCacheEntries = 4096;

/// The job, which has succeeded (else wrong_state, saying why that matters).
const api::Job& succeeded(const api::Job& job, const std::string& id, const std::string& why) {
  if (job.state != JobState::succeeded) {
    throw ServiceError(ServiceErrorCode::wrong_state,
                       "job " + id + " is " + std::string(api::to_string(job.state)) + "; " + why);
  }
  return job;
}

/// A run that did not succeed keeps no outputs: a complete PLY beside a VRML that did not fit
/// is half a result, and holds the space. Everything in the job's folder but its input goes.
void remove_outputs(const std::filesystem::path& dir) {
  std::error_code ignored;
  std::vector<std::filesystem::path> outputs;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ignored)) {
    if (!is_job_input(dir, entry.path())) outputs.push_back(entry.path());
  }
  for (const auto& path : outputs) std::filesystem::remove_all(path, ignored);
}

/// The part of a several-file upload that is the mesh (bundle_main.h).
UploadedFile::Part main_part(const std::vector<UploadedFile::Part>& files,
                             const std::optional<std::string>& main) {
  std::vector<std::string> names;
  names.reserve(files.size());
  for (const auto& file : files) names.push_back(file.name);
  const std::string chosen = choose_main_file(names, main, "the upload");
  return *std::find_if(files.begin(), files.end(),
                       [&](const UploadedFile::Part& file) { return file.name == chosen; });
}

/// An error met on a client's request, as the ServiceError it means, its message naming the
/// client's own file instead of the server's paths.
[[noreturn]] void rethrow_for_client(std::exception_ptr error, const ClientNames& names) {
  try {
    throw_as_service_error(std::move(error));
  } catch (const ServiceError& e) {
    throw ServiceError(e.code(), hide_server_paths(e.what(), names), e.field(), e.reason());
  } catch (const std::exception& e) {
    log_job_event("error", names.job_id, "upload_error", {{"error", e.what()}});
    throw ServiceError(ServiceErrorCode::internal, hide_server_paths(e.what(), names));
  }
}

/// This machine's name: a shared data dir's uploads/<host>/, and the lease owner (host:pid).
std::string host_name() {
  std::array<char, 256> name{};
  if (gethostname(name.data(), name.size() - 1) != 0 || name[0] == '\0') return "localhost";
  return name.data();
}

/// The upload folders (uploads/<host>/<pid>) of this host's nodes that are gone, and what an
/// earlier version left in uploads/<host>/ itself; a live node's folder stays.
void remove_dead_nodes_uploads(const std::filesystem::path& host_dir) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(host_dir, ec)) {
    const auto name = entry.path().filename().string();
    const bool is_pid = !name.empty() && name.size() <= 9 &&
                        name.find_first_not_of("0123456789") == std::string::npos;
    const bool alive = is_pid && (::kill(std::stoi(name), 0) == 0 || errno != ESRCH);
    if (!alive) std::filesystem::remove_all(entry.path(), ec);
  }
}

StoreWorkerOptions worker_options(const ServerConfig& config) {
  StoreWorkerOptions options;
  options.node = host_name() + ":" + std::to_string(getpid());
  options.threads = config.workers;
  options.lease = config.lease;
  options.heartbeat = config.heartbeat;
  options.jobs_dir = config.data_dir / "jobs";
  options.nice = config.worker_nice;
  return options;
}

}  // namespace

JobService::JobService(const ServerConfig& config, JobEngine& engine, Metrics& metrics)
    : config_(config),
      engine_(engine),
      metrics_(metrics),
      store_(open_job_store(config.store, config.data_dir)),
      shared_store_(dynamic_cast<PgJobStore*>(store_.get())),
      // Each node of a shared data dir receives into its own folder (uploads/<host>/<pid>):
      // several api nodes may share a host.
      uploads_dir_(shared_store_ != nullptr
                       ? config.data_dir / "uploads" / host_name() / std::to_string(getpid())
                       : config.data_dir / "uploads"),
      // On a shared store the spool is its rows too: every api node sees one spool.
      printing_(config.printers, config.data_dir / "countershade.db",
                shared_store_ != nullptr ? open_pg_spool_store(shared_store_->url()) : nullptr,
                config.spool_capacity, [this](const std::string& job_id) { invalidate(job_id); }),
      auto_print_retries_(
          Backoff{config.auto_print_retry_initial, config.auto_print_retry_max, 2.0},
          [this](const std::string& id, const std::string& printer) {
            return auto_print(id, printer);
          },
          [this](const std::string& id, const std::optional<api::AutoPrintRetry>& retry) {
            on_auto_print_change(id, retry);
          },
          [] { return now_ms(); }),
      queue_(
          config.queue_capacity, shared_store_ != nullptr ? 0 : config.workers,
          [this](const std::string& id, std::stop_token stop) { run_job(id, std::move(stop)); },
          config.worker_nice) {}

JobService::~JobService() {
  stop();
}

ServiceError JobService::missing(const std::string& id) {
  if (is_valid_job_id(id)) {
    if (const auto tombstone = store_->tombstone(id)) return gone_error("job", id, *tombstone);
  }
  return ServiceError(ServiceErrorCode::not_found, "no job " + id);
}

void JobService::start() {
  // Printers are driven by the nodes that take requests: a worker node runs no spooler. On a
  // shared store each printer is driven by the api node that holds its lock, and the others
  // stand by for it (spooler.h).
  if (config_.role != ServerRole::worker) printing_.start();
  // Bodies of uploads a previous run was receiving were never answered 201: drop them. A worker
  // node receives none.
  if (config_.role != ServerRole::worker) {
    if (shared_store_ != nullptr) remove_dead_nodes_uploads(uploads_dir_.parent_path());
    std::filesystem::remove_all(uploads_dir_);
    std::filesystem::create_directories(uploads_dir_);
  }
  std::filesystem::create_directories(config_.data_dir / "jobs");
  if (shared_store_ != nullptr) {
    start_shared_store();
    return;
  }
  // A kill -9 while a result (or preview) was written leaves its temporary; no writer runs yet.
  // Results sit in the job's folder, previews in a folder within it: both levels are cleaned.
  // A bundle's input/ holds the client's files, whatever their names: never cleaned.
  for (auto it = std::filesystem::recursive_directory_iterator(config_.data_dir / "jobs");
       it != std::filesystem::recursive_directory_iterator(); ++it) {
    if (!it->is_directory()) continue;
    if (it->path().filename() == "input" && it.depth() == 1) {
      it.disable_recursion_pending();
      continue;
    }
    remove_stale_temporaries(it->path());
  }
  for (const auto& id : store_->ids_in_state(JobState::running)) {
    const auto job = store_->find(id);
    if (job && job->cancel_requested) {
      publish(
          store_->transition(id, {JobState::running}, {.to = JobState::canceled, .finish = true}));
    } else {
      publish(store_->transition(id, {JobState::running}, {.to = JobState::queued}));
      log_job_event("info", id, "requeued", {{"reason", "restart"}});
    }
  }
  // Killed between "succeeded" and the spool's commit (or ours of the entry's id).
  for (const auto& [id, printer] : store_->unspooled_prints()) start_auto_print(id, printer);
  auto_print_retries_.start();
  for (auto& id : store_->ids_in_state(JobState::queued)) queue_.submit_recovered(std::move(id));
  // Removals a crash cut between the row and the files.
  for (const auto& dir : std::filesystem::directory_iterator(config_.data_dir / "jobs")) {
    const auto id = dir.path().filename().string();
    if (is_valid_job_id(id) && !store_->find(id) && store_->tombstone(id)) {
      std::filesystem::remove_all(dir.path());
    }
  }
  if (config_.retention_age.count() > 0 || config_.retention_budget_bytes > 0) {
    retention_thread_ = std::jthread([this](const std::stop_token& stop) { retention_loop(stop); });
  }
}

void JobService::stop() {
  if (retention_thread_.joinable()) {
    retention_thread_.request_stop();
    retention_thread_.join();
  }
  // Before the spooler: a retry meeting a stopping spool would only count a failure.
  auto_print_retries_.stop();
  if (store_worker_) store_worker_->stop();
  if (relay_) relay_->stop();
  queue_.stop();
  printing_.stop();
}

void JobService::retention_loop(const std::stop_token& stop) {
  std::unique_lock lock(retention_mutex_);
  do {
    lock.unlock();
    try {
      apply_retention(now_ms());
    } catch (const std::exception& e) {
      log_line("error", std::string("retention: ") + e.what());
    }
    lock.lock();
  } while (!retention_wake_.wait_for(lock, stop, config_.retention_interval, [] {
    return false;
  }) && !stop.stop_requested());
}

std::size_t JobService::apply_retention(std::int64_t now_ms) {
  const RetentionPolicy policy{config_.retention_age, config_.retention_budget_bytes};
  if (policy.max_age.count() == 0 && policy.budget_bytes == 0) return 0;
  std::lock_guard lock(removal_mutex_);
  std::map<std::string, StoredJob> stored;
  for (const auto& job : store_->finished_jobs()) {
    stored[job.id] = {job.id, job.finished_at_ms, 0,
                      !waiting_to_print(job.id, job.print_unspooled)};
  }
  // Every job's folder counts against the budget, also those that cannot go.
  std::vector<StoredJob> jobs;
  std::error_code ec;
  for (const auto& dir : std::filesystem::directory_iterator(config_.data_dir / "jobs", ec)) {
    const auto id = dir.path().filename().string();
    auto job = stored.contains(id) ? stored[id] : StoredJob{id};
    job.bytes = folder_bytes(dir.path());
    jobs.push_back(std::move(job));
  }
  std::size_t removed = 0;
  for (const auto& removal : plan_retention(std::move(jobs), policy, now_ms)) {
    removed += remove_finished(removal.id, removal.reason) ? 1 : 0;
  }
  return removed;
}

bool JobService::waiting_to_print(const std::string& id, bool print_unspooled) const {
  // Not spooled yet: being spooled, waiting to be tried again, or left for the next start. An
  // earlier print of the job (another printer, by hand) having ended says nothing about it.
  if (print_unspooled) return true;
  // Waiting for its printer's batch, or in a batch build not yet spooled: the build reads the
  // job's result when it is planned.
  if (auto_batch_.holds && auto_batch_.holds(id)) return true;
  const auto entry = printing_.newest_entry(id);
  return entry && !printer::is_final(entry->state);
}

bool JobService::remove_finished(const std::string& id, RemovalReason reason) {
  const auto job = store_->find(id);
  if (!job || !api::is_terminal(job->state)) return false;
  if (waiting_to_print(id, store_->print_unspooled(id))) return false;
  const auto dir = job_dir(id);
  const auto bytes = folder_bytes(dir);
  const auto tombstone = store_->remove(id, removal_reason_name(reason));
  if (!tombstone) return false;
  invalidate(id);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  log_job_event(
      "info", id, "removed",
      {{"reason", std::string(removal_reason_name(reason))},
       {"state", std::string(api::to_string(job->state))},
       {"bytes", std::to_string(bytes)},
       {"age_s",
        log_seconds(static_cast<double>(now_ms() - job->finished_at_ms.value_or(0)) / 1000.0)}});
  if (ec) log_job_event("warning", id, "remove_error", {{"error", ec.message()}});
  return true;
}

std::optional<api::Job> JobService::cancel_or_remove(const std::string& id) {
  const auto job = get(id);
  if (!job) throw missing(id);
  if (!api::is_terminal(job->state)) return cancel(id);
  std::lock_guard lock(removal_mutex_);
  if (!remove_finished(id, RemovalReason::deleted)) {
    if (!store_->find(id)) throw missing(id);
    throw ServiceError(ServiceErrorCode::wrong_state,
                       "job " + id + " is waiting to print; cancel its spool entry first");
  }
  return std::nullopt;
}

void JobService::require_space(std::uint64_t upload_bytes) const {
  if (config_.free_space_reserve_bytes == 0) return;  // off: the disk itself says when it is full
  const auto available = free_bytes(config_.data_dir);
  if (available >= config_.free_space_reserve_bytes &&
      available - config_.free_space_reserve_bytes >= upload_bytes) {
    return;
  }
  throw ServiceError(ServiceErrorCode::insufficient_space,
                     "the server keeps " + std::to_string(config_.free_space_reserve_bytes) +
                         " bytes of disk free and has " + std::to_string(available) +
                         ": no room for an upload of " + std::to_string(upload_bytes) +
                         " bytes; retry later",
                     "Content-Length");
}

std::filesystem::path JobService::job_dir(const std::string& id) const {
  return config_.data_dir / "jobs" / id;
}

std::filesystem::path JobService::upload_path(const std::string& job_id) const {
  return uploads_dir_ / (job_id + ".part");
}

std::optional<JobQueue::Reservation> JobService::reserve() {
  if (shared_store_ != nullptr) {
    // The queue is the store's, shared: the in-process one only counts uploads in progress.
    for (const auto& [state, count] : store_->count_by_state()) {
      if (state == JobState::queued && count >= static_cast<std::int64_t>(config_.queue_capacity)) {
        return std::nullopt;
      }
    }
  }
  return queue_.try_reserve();
}

std::vector<PrinterProfile> JobService::printer_profiles() const {
  return known_profiles(config_.printer_profiles, printing_.printers());
}

const PrinterProfile& JobService::default_printer_profile() const {
  return profile_for_printer(printing_.printers(), std::nullopt);
}

nlohmann::json JobService::engine_params(nlohmann::json params,
                                         const std::optional<PrintRequest>& print) const {
  const auto target = print ? std::optional(print->printer) : std::nullopt;
  params = with_printer_radius(std::move(params), printing_.printers(), target);
  return with_printer_profile(std::move(params), printing_.printers(), config_.printer_profiles,
                              target);
}

nlohmann::json JobService::check_params(const nlohmann::json& request) {
  nlohmann::json engine_request = request;
  const auto print = printing_.take_print_request(engine_request);
  try {
    engine_request = engine_params(std::move(engine_request), print);
    auto applied = engine_.apply_params(engine_request);
    if (print) applied["print"] = {{"printer", print->printer}};
    return applied;
  } catch (...) {
    throw_as_service_error(std::current_exception());
  }
}

api::Job JobService::create(const UploadedFile& upload, const nlohmann::json& request_params,
                            const std::optional<std::string>& expected_sha256,
                            JobQueue::Reservation reservation) {
  const auto dir = job_dir(upload.job_id);
  try {
    // Several files: the main one is the job's file, and the checksum is of its bytes.
    const auto main =
        upload.files.empty() ? std::nullopt : std::optional(main_part(upload.files, upload.main));
    const std::string sha256 = main ? main->sha256 : upload.sha256;
    if (expected_sha256 && *expected_sha256 != sha256) {
      throw ServiceError(ServiceErrorCode::checksum_mismatch,
                         "the " + (main ? "main file's" : std::string("upload's")) +
                             " SHA-256 is " + sha256 + ", not the expected " + *expected_sha256 +
                             " (truncated or altered in transit?)",
                         "sha256");
    }
    api::Job job;
    job.id = upload.job_id;
    job.filename = main ? main->name : upload.filename;
    job.size_bytes = upload.size_bytes;
    job.sha256 = sha256;
    job.params = check_params(request_params);
    // What a run uses: the engine's params only; the print request is kept in its own column.
    nlohmann::json engine_request = request_params;
    const auto print = printing_.take_print_request(engine_request);
    engine_request = engine_params(std::move(engine_request), print);
    store_input(upload, dir, job);
    job.created_at_ms = now_ms();
    const auto event = insert_job(job, engine_request, print);
    // Logged before the job is queued: a free worker may start it at once, and its "started"
    // line must not come before "accepted" (deploy.job_log failed about 1 run in 3).
    log_job_event("info", job.id, "accepted",
                  {{"file", job.filename},
                   {"format", job.format},
                   {"bytes", std::to_string(job.size_bytes)},
                   {"vertices", std::to_string(job.vertex_count.value_or(0))}});
    // A shared store's workers hear of it by NOTIFY; the reservation goes with this scope.
    if (shared_store_ == nullptr) queue_.submit(std::move(reservation), job.id);
    publish(event);
    return get(job.id).value_or(job);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove_all(upload.path, ignored);
    std::filesystem::remove_all(dir, ignored);
    throw;
  }
}

api::JobEvent JobService::insert_job(const api::Job& job, const nlohmann::json& engine_request,
                                     const std::optional<PrintRequest>& print) {
  return insert_or_refuse([&] {
    return store_->insert(job, engine_request,
                          print ? std::optional(print->printer) : std::nullopt);
  });
}

void JobService::store_input(const UploadedFile& upload, const std::filesystem::path& dir,
                             api::Job& job) {
  try {
    std::filesystem::path input;
    if (!upload.files.empty()) {
      // Several files: their folder becomes the input as it is.
      const std::string main = job.filename;
      job.format = std::string(format_name(engine_.recognise(upload.path / main, main)));
      store_bundle_input(upload.path, main, dir);
      input = job_input_path(dir, job.format);
    } else if (upload.zip_type || is_zip_name(upload.filename) || starts_like_zip(upload.path)) {
      input = store_zip_input(upload, dir, job);
    } else {
      const auto format = engine_.recognise(upload.path, upload.filename);
      job.format = std::string(format_name(format));
      std::filesystem::create_directories(dir);
      input = dir / ("input." + job.format);
      std::filesystem::rename(upload.path, input);
      fsync_directory(dir);
      fsync_directory(dir.parent_path());
    }
    const MeshHeader header = engine_.probe(input);
    job.vertex_count = header.vertex_count;
    job.face_count = header.face_count;
  } catch (...) {
    rethrow_for_client(std::current_exception(),
                       {config_.data_dir, upload.job_id, upload.filename});
  }
}

std::filesystem::path JobService::store_zip_input(const UploadedFile& upload,
                                                  const std::filesystem::path& dir, api::Job& job) {
  const ZipLimits limits{config_.zip_entry_limit, config_.zip_unpacked_limit_bytes,
                         config_.zip_ratio_limit};
  // Every entry is checked, and the main file chosen, before anything is written.
  const ZipContents contents = check_zip(upload.path, limits);
  const std::string main = choose_main_file(contents.files, upload.main, "the ZIP");
  std::filesystem::create_directories(dir);
  // Unpacked beside the job's other files and renamed once complete: a crash leaves no
  // half-unpacked input (and no job: its row comes after).
  const auto staging = bundle_staging_dir(dir);
  unpack_zip(upload.path, staging, limits);
  const auto base = std::filesystem::path(main).filename().string();
  job.format = std::string(format_name(engine_.recognise(staging / main, base)));
  store_bundle_input(staging, main, dir);
  std::filesystem::remove(upload.path);
  return job_input_path(dir, job.format);
}

void JobService::invalidate(const std::string& id) {
  std::lock_guard lock(cache_mutex_);
  ++cache_generation_;
  job_cache_.erase(id);
  document_cache_.erase(id);
}

std::optional<api::Job> JobService::get(const std::string& id) {
  if (!is_valid_job_id(id)) return std::nullopt;
  std::optional<api::Job> job;
  std::uint64_t generation = 0;
  {
    std::lock_guard lock(cache_mutex_);
    if (const auto it = job_cache_.find(id); it != job_cache_.end()) job = it->second;
    generation = cache_generation_;
  }
  if (!job) {
    job = store_->find(id);
    if (!job) return job;
    std::lock_guard lock(cache_mutex_);
    // With a shared store other nodes change rows, and this node hears of it by a NOTIFY that
    // a lost connection can drop: only a finished job's row, which no node changes any more,
    // is kept.
    const bool cacheable = shared_store_ == nullptr || api::is_terminal(job->state);
    if (generation == cache_generation_ && cacheable) {
      // Bounded: a full cache starts again (rows are cheap to read back).
      if (job_cache_.size() >= kCacheEntries) job_cache_.clear();
      job_cache_.emplace(id, *job);
    }
  }
  if (job->state == JobState::queued) {
    // With a shared store the queue is the store's rows, which any node's worker claims.
    if (shared_store_ != nullptr) {
      job->queue_position = shared_store_->queue_position(id);
    } else if (const auto position = queue_.position(id)) {
      job->queue_position = static_cast<std::int64_t>(*position);
    }
  } else if (job->state == JobState::running) {
    std::lock_guard lock(live_mutex_);
    if (const auto it = live_.find(id); it != live_.end()) {
      if (it->second.stage) job->stage = stage_name(*it->second.stage);
      job->progress = it->second.progress;
    } else if (const auto remote = remote_progress_.find(id); remote != remote_progress_.end()) {
      job->stage = remote->second.first;
      job->progress = remote->second.second;
    }
    job->cancel_requested |= user_canceled_.contains(id);
  } else if (job->state == JobState::succeeded) {
    job->progress = 1;
    add_spool_entry(*job);
  }
  return job;
}

std::optional<std::string> JobService::job_document(const std::string& id) {
  std::uint64_t generation = 0;
  {
    std::lock_guard lock(cache_mutex_);
    if (const auto it = document_cache_.find(id); it != document_cache_.end()) return *it->second;
    generation = cache_generation_;
  }
  const auto job = get(id);
  if (!job) return std::nullopt;
  auto document = std::make_shared<const std::string>(nlohmann::json(*job).dump());
  if (api::is_terminal(job->state)) {
    std::lock_guard lock(cache_mutex_);
    if (generation == cache_generation_) {
      if (document_cache_.size() >= kCacheEntries) document_cache_.clear();
      document_cache_.emplace(id, document);
    }
  }
  return *document;
}

api::JobListPage JobService::list(std::optional<JobState> state, std::optional<std::string> cursor,
                                  int limit) {
  try {
    auto page = store_->list(state, std::move(cursor), limit);
    for (auto& job : page.jobs) {
      if (job.state == JobState::succeeded) add_spool_entry(job);
    }
    return page;
  } catch (const std::invalid_argument&) {
    throw ServiceError(ServiceErrorCode::bad_cursor, "the cursor is not one this server gave",
                       "cursor");
  }
}

api::Job JobService::cancel(const std::string& id) {
  auto job = get(id);
  if (!job) throw missing(id);
  if (api::is_terminal(job->state)) {
    throw ServiceError(ServiceErrorCode::already_finished,
                       "job " + id + " is already " + std::string(api::to_string(job->state)) +
                           "; nothing to cancel");
  }
  if (shared_store_ != nullptr) return cancel_shared(id);
  if (queue_.remove_queued(id)) {
    publish(store_->transition(id, {JobState::queued}, {.to = JobState::canceled, .finish = true}));
    log_job_event("info", id, "canceled", {{"while", "queued"}});
    return get(id).value();
  }
  // Running (or just taken by a worker): the engine stops at its next checkpoint.
  store_->set_cancel_requested(id);
  invalidate(id);
  {
    std::lock_guard lock(live_mutex_);
    user_canceled_.insert(id);
  }
  queue_.request_stop(id);
  log_job_event("info", id, "cancel_requested");
  return get(id).value();
}

void JobService::add_spool_entry(api::Job& job) const {
  job.results = result_files(job_dir(job.id));
  if (const auto entry = printing_.newest_entry(job.id)) {
    job.spool_entry = api::JobSpoolEntry{entry->id, entry->printer, to_api(entry->state)};
  }
  job.auto_print_retry = auto_print_retries_.find(job.id);
  if (auto_batch_.find) job.auto_batch = auto_batch_.find(job.id);
}

JobService::PrintOutcome JobService::print(const std::string& id, const std::string& printer) {
  const auto found = get(id);
  if (!found) throw missing(id);
  const auto& job = succeeded(*found, id, "only a succeeded job can be printed");
  printing_.require_printer(printer, "printer");
  if (auto active = printing_.newest_entry(id, printer);
      active && !printer::is_final(active->state)) {
    return {std::move(*active), true};
  }
  if (auto_batch_.enqueue) {
    printing_.check_prepared_for(job, printer);
    if (auto batch = auto_batch_.enqueue(id, printer, true)) {
      invalidate(id);
      return {{}, false, std::move(batch)};
    }
  }
  auto entry = printing_.submit(job, printer, job_dir(id) / "result.wrl");
  log_job_event("info", id, "spooled",
                {{"printer", printer}, {"entry", std::to_string(entry.id)}, {"auto", "no"}});
  return {std::move(entry), false};
}

void JobService::start_auto_print(const std::string& id, const std::string& printer) {
  std::optional<std::string> error;
  {
    // Several paths may learn of one success (this node's worker, the event relay, a start's
    // unspooled prints): the first spools, the others find the entry recorded or the wait.
    std::lock_guard lock(auto_print_mutex_);
    if (!store_->print_unspooled(id) || auto_print_retries_.find(id)) return;
    error = auto_print_locked(id, printer);
  }
  if (error) {
    auto_print_retries_.failed(id, printer, *error);
  } else {
    on_auto_print_change(id, std::nullopt);  // ends the streams that waited for the print
  }
}

std::optional<std::string> JobService::auto_print(const std::string& id,
                                                  const std::string& printer) {
  std::lock_guard lock(auto_print_mutex_);
  return auto_print_locked(id, printer);
}

std::optional<std::string> JobService::auto_print_locked(const std::string& id,
                                                         const std::string& printer) {
  const auto job = store_->find(id);
  if (!job) return std::nullopt;  // removed: nothing is left to print
  try {
    // To a batching printer the print waits for the batch, durably (auto_batcher.h); entry 0
    // records that it was handed over (a crash before it: the next start hands it again, and
    // the batcher finds the wait it already has).
    if (auto_batch_.enqueue) {
      printing_.check_prepared_for(*job, printer);
      if (auto_batch_.enqueue(id, printer, false)) {
        store_->set_print_entry(id, 0);
        invalidate(id);
        return std::nullopt;
      }
    }
    // An entry may exist already: a crash came between the spool's commit and ours, or another
    // api node heard of the success too. The submit checks again in its transaction (once).
    auto entry = printing_.newest_entry(id, printer);
    if (!entry) {
      entry = printing_.submit(*job, printer, job_dir(id) / "result.wrl",
                               printer::Spooler::Resubmit::once);
      log_job_event("info", id, "spooled",
                    {{"printer", printer}, {"entry", std::to_string(entry->id)}, {"auto", "yes"}});
    }
    store_->set_print_entry(id, entry->id);
  } catch (const std::exception& e) {
    return hide_server_paths(e.what(), {config_.data_dir, id, job->filename});
  }
  return std::nullopt;
}

void JobService::on_auto_print_change(const std::string& id,
                                      const std::optional<api::AutoPrintRetry>& retry) {
  invalidate(id);
  if (retry) {
    const auto wait_s = static_cast<double>(retry->next_attempt_ms - now_ms()) / 1000.0;
    log_job_event("warning", id, "auto_print_retry",
                  {{"printer", retry->printer},
                   {"attempts", std::to_string(retry->attempts)},
                   {"error", retry->last_error},
                   {"next_in_s", log_seconds(std::max(0.0, wait_s))}});
  }
  hub_.publish(auto_print_event(id, retry));
}

std::optional<api::JobEvent> JobService::auto_print_wait_event(const std::string& id) {
  const auto retry = auto_print_retries_.find(id);
  if (!retry) return std::nullopt;
  return auto_print_event(id, retry);
}

api::JobEvent JobService::auto_print_event(const std::string& id,
                                           const std::optional<api::AutoPrintRetry>& retry) {
  // After the job's last state event N (its "succeeded"), as "N.k" like progress: live only.
  const auto history = store_->events_after(id, 0);
  api::JobEvent event;
  event.id = history.empty() ? 0 : history.back().id;
  event.progress_index = ++auto_print_events_;
  event.type = api::JobEventType::auto_print;
  event.job_id = id;
  event.state = JobState::succeeded;
  event.progress = 1;
  event.auto_print_retry = retry;
  event.at_ms = now_ms();
  return event;
}

std::filesystem::path JobService::result_file(const std::string& id, const std::string& name) {
  const auto job = get(id);
  if (!job) throw missing(id);
  succeeded(*job, id, "results exist once it has succeeded");
  return job_dir(id) / name;
}

Gauges JobService::gauges() {
  // A walk of the data dir per scrape: a few files per job, cheap next to a scrape interval.
  auto by_state = store_->count_by_state();
  std::size_t queued = queue_.depth();
  if (shared_store_ != nullptr) {
    queued = 0;
    for (const auto& [state, count] : by_state) {
      if (state == JobState::queued) queued = static_cast<std::size_t>(count);
    }
  }
  return {std::move(by_state),
          queued,
          store_worker_ ? store_worker_->running() : queue_.running(),
          hub_.listener_count(),
          folder_bytes(config_.data_dir),
          free_bytes(config_.data_dir),
          config_.free_space_reserve_bytes};
}

void JobService::publish(const std::optional<api::JobEvent>& event) {
  if (!event) return;
  invalidate(event->job_id);
  {
    std::lock_guard lock(live_mutex_);
    if (const auto it = live_.find(event->job_id); it != live_.end()) {
      it->second.state_event = event->id;
      it->second.progress_index = 0;
    }
  }
  hub_.publish(*event);
}

void JobService::finish_stage(Live& live) {
  if (!live.stage) return;
  const double seconds = static_cast<double>(now_ms() - live.stage_started_ms) / 1000.0;
  metrics_.observe_stage_seconds(std::string(stage_name(*live.stage)), seconds);
}

void JobService::on_progress(const std::string& id, Stage stage, double fraction) {
  std::uint64_t state_event = 0;
  std::uint32_t k = 0;
  {
    std::lock_guard lock(live_mutex_);
    auto& live = live_[id];
    const bool new_stage = stage != live.stage;
    if (new_stage) {
      finish_stage(live);
      live.stage = stage;
      live.stage_started_ms = now_ms();
      live.last_published = -1;
      log_job_event("info", id, "stage", {{"stage", std::string(stage_name(stage))}});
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
  hub_.publish(event);
  if (shared_store_ != nullptr) {
    // Progress is worth a stream's while, never a run's: a store that cannot take it now
    // loses it, and the run goes on.
    try {
      shared_store_->notify_progress(event);
    } catch (const std::exception&) {
    }
  }
}

void JobService::run_job(const std::string& id, std::stop_token stop) {
  const auto job = store_->find(id);
  if (!job || job->state != JobState::queued) return;
  if (job->cancel_requested) {
    publish(store_->transition(id, {JobState::queued}, {.to = JobState::canceled, .finish = true}));
    return;
  }
  const auto started_ms = start_run(*job);
  const auto event = run_engine(*job, std::move(stop), started_ms);
  end_run(id);
  publish(event);
  // After "succeeded" is out, so that every auto_print event follows it in the job's stream.
  if (event && event->state == JobState::succeeded && job->params.contains("print")) {
    start_auto_print(id, job->params["print"].value("printer", std::string()));
  }
}

std::int64_t JobService::start_run(const api::Job& job) {
  {
    std::lock_guard lock(live_mutex_);
    live_[job.id] = Live{};
  }
  publish(transition_durably(job.id, {JobState::queued},
                             {.to = JobState::running, .start_attempt = true}));
  if (job.attempts == 0) {
    metrics_.observe_queue_seconds(static_cast<double>(now_ms() - job.created_at_ms) / 1000.0);
  }
  const auto started_ms = now_ms();
  log_job_event(
      "info", job.id, "started",
      {{"attempt", std::to_string(job.attempts + 1)},
       {"queued_s", log_seconds(static_cast<double>(started_ms - job.created_at_ms) / 1000.0)}});
  return started_ms;
}

std::optional<api::JobEvent> JobService::run_engine(const api::Job& job, std::stop_token stop,
                                                    std::int64_t started_ms) {
  const std::string& id = job.id;
  const auto control = run_control(id, std::move(stop));
  std::optional<api::JobEvent> event;
  bool succeeded = false;
  try {
    const auto report = engine_.run(job_input_path(job_dir(id), job.format),
                                    store_->request_params(id), job_dir(id), control);
    event =
        transition_durably(id, {JobState::running},
                           {.to = JobState::succeeded, .report = to_json(report), .finish = true});
    succeeded = true;
    // The engine counts the rays it cast on the mesh as cleaned; a header's vertex count is
    // no measure of that (an OBJ declares none, and cleaning drops vertices).
    if (report.ambient_occlusion.rays_per_second > 0) {
      metrics_.observe_rays_per_second(report.ambient_occlusion.rays_per_second);
    }
    log_job_event("info", id, "succeeded",
                  {{"seconds", log_seconds(static_cast<double>(now_ms() - started_ms) / 1000.0)},
                   {"vertices", std::to_string(report.mesh.vertices)}});  // as printed
  } catch (...) {
    if (!succeeded) remove_outputs(job_dir(id));
    auto failure = job_failure_from(std::current_exception());
    failure.message =
        hide_server_paths(std::move(failure.message), {config_.data_dir, id, job.filename});
    event = record_unsucceeded(id, failure);
  }
  return event;
}

std::optional<api::JobEvent> JobService::transition_durably(const std::string& id,
                                                            std::initializer_list<JobState> from,
                                                            const Transition& change) {
  return commit_durably(
      id, change.to, [this] { return queue_.stopping(); },
      [&] { return store_->transition(id, from, change); });
}

std::optional<api::JobEvent> JobService::record_unsucceeded(const std::string& id,
                                                            const JobFailure& failure) {
  bool user_cancel = false;
  {
    std::lock_guard lock(live_mutex_);
    user_cancel = user_canceled_.contains(id);
  }
  if (failure.code == FailureCode::canceled && !user_cancel) {
    // Stopped by a server shutdown: the job runs again at the next start.
    auto event = transition_durably(id, {JobState::running}, {.to = JobState::queued});
    log_job_event("info", id, "requeued", {{"reason", "shutdown"}});
    return event;
  }
  if (failure.code == FailureCode::canceled) {
    auto event =
        transition_durably(id, {JobState::running}, {.to = JobState::canceled, .finish = true});
    log_job_event("info", id, "canceled", {{"while", "running"}});
    return event;
  }
  auto event = transition_durably(
      id, {JobState::running}, {.to = JobState::failed, .error = to_api(failure), .finish = true});
  log_job_event(
      "warning", id, "failed",
      {{"code", std::string(failure_code_name(failure.code))}, {"message", failure.message}});
  return event;
}

void JobService::end_run(const std::string& id) {
  std::lock_guard lock(live_mutex_);
  if (const auto it = live_.find(id); it != live_.end()) {
    finish_stage(it->second);
    live_.erase(it);
  }
  user_canceled_.erase(id);
}

RunControl JobService::run_control(const std::string& id, std::stop_token stop) {
  RunControl control;
  control.stop = std::move(stop);
  control.threads = config_.engine_threads;
  control.on_progress = [this, id](Stage stage, double fraction) {
    on_progress(id, stage, fraction);
  };
  return control;
}

void JobService::start_shared_store() {
  // Every role follows the events other nodes write; only worker nodes run jobs.
  relay_ = std::make_unique<StoreEventRelay>(
      shared_store_->url(),
      [this](const pg::Notification& notification) { on_store_notification(notification); });
  if (config_.role != ServerRole::api) {
    StoreWorkerHooks hooks;
    hooks.run = [this](const Claim& claim, const std::filesystem::path& out_dir,
                       std::stop_token stop) {
      return run_attempt(claim, out_dir, std::move(stop));
    };
    hooks.on_event = [this](const api::JobEvent& event) { on_worker_event(event); };
    store_worker_ = std::make_unique<StoreWorker>(*shared_store_, worker_options(config_),
                                                  std::move(hooks), metrics_);
    store_worker_->start();
  }
  if (config_.role != ServerRole::worker) {
    for (const auto& [id, printer] : store_->unspooled_prints()) start_auto_print(id, printer);
    auto_print_retries_.start();
  }
  if (config_.role != ServerRole::worker &&
      (config_.retention_age.count() > 0 || config_.retention_budget_bytes > 0)) {
    retention_thread_ = std::jthread([this](const std::stop_token& stop) { retention_loop(stop); });
  }
}

AttemptResult JobService::run_attempt(const Claim& claim, const std::filesystem::path& out_dir,
                                      std::stop_token stop) {
  const auto& id = claim.job_id;
  const auto job = store_->find(id);
  if (!job) return {{}, JobFailure{FailureCode::internal, "job " + id + " is not in the store"}};
  {
    std::lock_guard lock(live_mutex_);
    live_[id] = Live{};
    live_[id].state_event = claim.event.id;
  }
  if (claim.attempt == 1) {
    metrics_.observe_queue_seconds(static_cast<double>(now_ms() - job->created_at_ms) / 1000.0);
  }
  AttemptResult result;
  try {
    const auto report =
        engine_.run(job_input_path(job_dir(id), job->format), store_->request_params(id), out_dir,
                    run_control(id, std::move(stop)));
    if (report.ambient_occlusion.rays_per_second > 0) {
      metrics_.observe_rays_per_second(report.ambient_occlusion.rays_per_second);
    }
    result.report = to_json(report);
  } catch (...) {
    auto failure = job_failure_from(std::current_exception());
    failure.message =
        hide_server_paths(std::move(failure.message), {config_.data_dir, id, job->filename});
    result.failure = std::move(failure);
  }
  end_run(id);
  return result;
}

void JobService::on_worker_event(const api::JobEvent& event) {
  publish(event);
  if (event.state != JobState::succeeded || config_.role == ServerRole::worker) return;
  // After "succeeded" is out, as on one node. A worker-only node leaves the print to the
  // node that runs the spooler, which learns of the success through its relay.
  if (const auto job = store_->find(event.job_id); job && job->params.contains("print")) {
    start_auto_print(event.job_id, job->params["print"].value("printer", std::string()));
  }
}

void JobService::on_store_notification(const pg::Notification& notification) {
  if (notification.channel == kEventsChannel) {
    on_store_event(notification.payload);
  } else if (notification.channel == kProgressChannel) {
    on_remote_progress(nlohmann::json::parse(notification.payload).get<api::JobEvent>());
  }
}

void JobService::on_remote_progress(const api::JobEvent& event) {
  {
    std::lock_guard lock(live_mutex_);
    // Run here: published already, by on_progress.
    if (live_.contains(event.job_id)) return;
    remote_progress_[event.job_id] = {event.stage, event.progress};
  }
  hub_.publish(event);
}

void JobService::on_store_event(const std::string& id) {
  invalidate(id);
  {
    // A new state ends the progress of the one before.
    std::lock_guard lock(live_mutex_);
    remote_progress_.erase(id);
  }
  // Streams skip the ids they have sent, so the job's whole history is safe to hand over; it
  // is only read when a stream here follows the job.
  if (hub_.has_listeners(id)) {
    for (const auto& event : store_->events_after(id, 0)) hub_.publish(event);
  }
  // The node that runs the spooler prints a job that succeeded on a worker-only node as soon
  // as it hears of it; start_auto_print spools it once however often it hears.
  if (config_.role == ServerRole::worker || !store_->print_unspooled(id)) return;
  if (const auto job = store_->find(id); job && job->params.contains("print")) {
    start_auto_print(id, job->params["print"].value("printer", std::string()));
  }
}

api::Job JobService::cancel_shared(const std::string& id) {
  // A claim racing this waits for the row, so exactly one of them wins it.
  if (const auto event =
          store_->transition(id, {JobState::queued}, {.to = JobState::canceled, .finish = true})) {
    publish(event);
    log_job_event("info", id, "canceled", {{"while", "queued"}});
    return get(id).value();
  }
  store_->set_cancel_requested(id);
  invalidate(id);
  if (store_worker_) store_worker_->cancel(id);  // runs here: stop now, not at the heartbeat
  log_job_event("info", id, "cancel_requested");
  return get(id).value();
}

}  // namespace countershade::server
