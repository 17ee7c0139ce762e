#pragma once
// Previews of finished jobs: PNGs rendered by the engine off the I/O threads and cached in the
// job's folder as jobs/<id>/previews/<kind>-<view>-<size>.png (written atomically, so a cached
// file is always whole). The first request for a picture renders it on this service's own
// small thread pool; requests for the same picture that arrive while it renders wait for that
// render instead of starting another. HTTP-free: preview_route.h turns outcomes into answers.

#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <variant>
#include <vector>

#include "server/config.h"
#include "server/jobs/job_engine.h"
#include "server/jobs/job_service.h"
#include "server/jobs/service_error.h"
#include "server/jobs/task_pool.h"

namespace countershade::server {

class PreviewService {
 public:
  /// The cached file, or why there is none (no_preview: no preview inputs; stopping; internal).
  using Outcome = std::variant<std::filesystem::path, ServiceError>;
  using Done = std::function<void(Outcome)>;

  PreviewService(const ServerConfig& config, JobService& service);
  ~PreviewService();
  PreviewService(const PreviewService&) = delete;
  PreviewService& operator=(const PreviewService&) = delete;

  /// Where the picture of a succeeded job is cached, and whether it is there yet. Throws
  /// ServiceError not_found (unknown job) or wrong_state (not succeeded).
  struct Location {
    std::filesystem::path job_dir;
    std::filesystem::path png;
    bool cached = false;
  };
  Location locate(const std::string& job_id, const PreviewRequest& request);

  /// Makes sure the picture exists, then calls done once, from a pool thread (or at once when
  /// it already exists). Concurrent calls for one picture share one render.
  void render(const Location& where, const PreviewRequest& request, Done done);

  /// Cancels renders in progress, drops the callers still waiting and joins the pool; render()
  /// afterwards answers stopping. Called before the I/O threads stop (callers post to them).
  void stop();

 private:
  void run(const Location& where, const PreviewRequest& request);

  const ServerConfig& config_;
  JobService& service_;
  std::mutex mutex_;
  std::map<std::filesystem::path, std::vector<Done>> waiting_;  // by png, renders in flight
  bool stopped_ = false;
  std::stop_source stop_;
  TaskPool pool_;  // last: its threads use everything above
};

}  // namespace countershade::server
