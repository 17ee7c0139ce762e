#include "server/jobs/preview_service.h"

#include <sys/resource.h>
#include <unistd.h>

#include "engine/base/errors.h"
#include "server/jobs/client_paths.h"
#include "server/log.h"

namespace countershade::server {
namespace {

// Two renders at once: a large picture does not hold up a small one, and the machine keeps
// its cores for jobs and I/O.
constexpr std::size_t kRenderThreads = 2;

ServiceError error_of(const std::exception_ptr& failure, const std::string& what,
                      const ClientNames& names) {
  using Code = ServiceErrorCode;
  try {
    std::rethrow_exception(failure);
  } catch (const PreviewUnavailable& e) {
    return ServiceError(Code::no_preview, hide_server_paths(what + ": " + e.what(), names));
  } catch (const Canceled&) {
    return ServiceError(Code::stopping, what + ": the server is stopping; retry later");
  } catch (const std::exception& e) {
    log_line("error", what + ": " + e.what());
    return ServiceError(Code::internal, hide_server_paths(what + ": " + e.what(), names));
  }
}

}  // namespace

PreviewService::PreviewService(const ServerConfig& config, JobService& service)
    : config_(config), service_(service), pool_(kRenderThreads) {}

PreviewService::~PreviewService() {
  stop();
}

PreviewService::Location PreviewService::locate(const std::string& job_id,
                                                const PreviewRequest& request) {
  Location where;
  where.png = service_.result_file(job_id, "previews/" + request.file_name());
  where.job_dir = where.png.parent_path().parent_path();
  where.cached = std::filesystem::exists(where.png);
  return where;
}

void PreviewService::render(const Location& where, const PreviewRequest& request, Done done) {
  bool stopping = false;
  {
    std::lock_guard lock(mutex_);
    stopping = stopped_;
    if (!stopping && !std::filesystem::exists(where.png)) {
      auto& waiters = waiting_[where.png];
      waiters.push_back(std::move(done));
      if (waiters.size() == 1) pool_.post([this, where, request] { run(where, request); });
      return;
    }
  }
  // Answered here, outside the lock: stopping, or a render finished since locate().
  if (stopping)
    done(ServiceError(ServiceErrorCode::stopping, "the server is stopping; retry later"));
  else
    done(where.png);
}

void PreviewService::run(const Location& where, const PreviewRequest& request) {
  if (stop_.stop_requested()) return;  // stop() has dropped the callers
  // Like job threads (job_queue.cpp): best effort, so status calls keep the CPU first.
  if (config_.worker_nice != 0)
    setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), config_.worker_nice);
  RunControl control;
  control.stop = stop_.get_token();
  control.threads = config_.engine_threads;
  std::optional<ServiceError> error;
  try {
    service_.engine().render_preview(where.job_dir, request, where.png, control);
  } catch (...) {
    error = error_of(std::current_exception(), "preview " + where.png.filename().string(),
                     {config_.data_dir, where.job_dir.filename().string(), ""});
  }
  std::vector<Done> waiters;
  {
    std::lock_guard lock(mutex_);
    const auto it = waiting_.find(where.png);
    if (it == waiting_.end()) return;  // stop() dropped them
    waiters = std::move(it->second);
    waiting_.erase(it);
  }
  for (auto& done : waiters) {
    if (error) {
      done(*error);
    } else {
      done(where.png);
    }
  }
}

void PreviewService::stop() {
  std::map<std::filesystem::path, std::vector<Done>> dropped;
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
    dropped.swap(waiting_);
  }
  dropped.clear();  // outside the lock: a caller's destructor may close its connection
  stop_.request_stop();
  pool_.join();
}

}  // namespace countershade::server
