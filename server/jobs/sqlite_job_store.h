#pragma once
// The job table in SQLite (WAL, synchronous=FULL through engine/base/sqlite_database.h), in the
// data dir's countershade.db beside the spooler's tables: one machine, no server to run.
// One writer connection and one reader connection, each behind its own mutex; WAL lets status
// reads run while a transition commits.

#include <filesystem>
#include <mutex>

#include "engine/base/sqlite_database.h"
#include "server/jobs/job_store.h"

namespace countershade::server {

class SqliteJobStore final : public JobStore {
 public:
  explicit SqliteJobStore(const std::filesystem::path& file);

  api::JobEvent insert(const api::Job& job, const nlohmann::json& request_params,
                       const std::optional<std::string>& print_printer) override;
  std::optional<api::JobEvent> transition(const std::string& id,
                                          std::initializer_list<api::JobState> from,
                                          const Transition& change) override;
  void set_cancel_requested(const std::string& id) override;
  void set_print_entry(const std::string& id, std::int64_t spool_entry_id) override;
  std::vector<std::pair<std::string, std::string>> unspooled_prints() override;
  bool print_unspooled(const std::string& id) override;
  std::optional<api::Job> find(const std::string& id) override;
  api::JobListPage list(std::optional<api::JobState> state, std::optional<std::string> after,
                        int limit) override;
  nlohmann::json request_params(const std::string& id) override;
  std::vector<std::string> ids_in_state(api::JobState state) override;
  std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) override;
  std::vector<std::pair<api::JobState, std::int64_t>> count_by_state() override;
  std::vector<FinishedJob> finished_jobs() override;
  std::optional<Tombstone> remove(const std::string& id, std::string_view reason) override;
  std::optional<Tombstone> tombstone(const std::string& id) override;

 private:
  std::mutex write_mutex_;
  sqlite::Database writer_;
  std::mutex read_mutex_;
  sqlite::Database reader_;
  sqlite::Statement find_;
};

}  // namespace countershade::server
