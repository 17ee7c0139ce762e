#pragma once
// The build store in the jobs' SQLite file (its own component "builds" in schema_versions,
// like the spooler's): the default, one node per data dir. One writer and one reader
// connection, each behind its own mutex; the single writer serialises batch planning, so a
// job's wait can only point to the batch that changed it last.

#include <filesystem>
#include <mutex>

#include "engine/base/sqlite_database.h"
#include "server/jobs/build_store.h"

namespace countershade::server {

class SqliteBuildStore final : public BuildStore {
 public:
  explicit SqliteBuildStore(const std::filesystem::path& file);

  bool shared() const override { return false; }
  api::JobEvent insert(const api::Build& build) override;
  std::optional<api::JobEvent> transition(const std::string& id,
                                          std::initializer_list<api::JobState> from,
                                          const BuildTransition& change) override;
  std::optional<BuildStart> start(const std::string& id) override;
  std::optional<api::JobEvent> end_attempt(const std::string& id, std::int64_t attempt,
                                           const BuildTransition& change,
                                           const std::function<void()>& while_locked) override;
  /// One node per data dir: the run is this node's while the build is running in it.
  bool holds_run(const std::string& id, std::int64_t attempt) override;
  void set_cancel_requested(const std::string& id) override;
  void notify_progress(const api::JobEvent&) override {}
  /// Every running build: one node per data dir, so at its start none is planned.
  std::vector<std::string> abandoned_running() override;
  bool lead_batching() override { return true; }

  BatchWait add_batch_wait(const std::string& job_id, const std::string& printer,
                           std::int64_t now_ms, bool renew) override;
  void drop_batch_wait(const std::string& job_id) override;
  std::optional<BatchWait> batch_wait(const std::string& job_id) override;
  bool batch_holds(const std::string& job_id) override;
  std::vector<BatchWait> waiting_prints() override;
  std::optional<api::JobEvent> insert_batch(api::Build& build, const std::string& printer,
                                            const std::optional<std::string>& from_build) override;
  std::vector<std::pair<std::string, std::string>> unsettled_batches() override;
  std::vector<std::string> batch_members(const std::string& build_id) override;
  void settle_batch(const std::string& build_id) override;
  void set_print_entry(const std::string& id, std::int64_t spool_entry_id) override;

  std::optional<api::Build> find(const std::string& id) override;
  std::vector<api::Build> list(int limit) override;
  std::vector<std::string> ids_in_state(api::JobState state) override;
  std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) override;
  std::optional<Tombstone> remove(const std::string& id, std::string_view reason) override;
  std::optional<Tombstone> tombstone(const std::string& id) override;

 private:
  /// The change, in the caller's transaction; the caller holds write_mutex_.
  std::optional<api::JobEvent> apply_transition(const std::string& id,
                                                std::initializer_list<api::JobState> from,
                                                const BuildTransition& change);
  /// The build's attempt count, when it is running; the caller holds write_mutex_.
  std::optional<std::int64_t> running_attempt_locked(const std::string& id);
  /// A batch build spooled or given up (or unknown); the caller holds write_mutex_.
  bool batch_settled_locked(const std::string& build_id);

  std::mutex write_mutex_;
  sqlite::Database writer_;
  std::mutex read_mutex_;
  sqlite::Database reader_;
};

}  // namespace countershade::server
