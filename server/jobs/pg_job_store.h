#pragma once
// The job table in PostgreSQL, shared by every node of one service (`store` set to a
// postgresql:// URL). Same tables and contract as the SQLite store (job_store.h); each state
// change is a single statement (an UPDATE guarded by the states it may come from, whose
// RETURNING feeds the INSERT of the event), so it is atomic without a client-side transaction
// and a change racing another on the same row waits for it and re-checks the state.
// One writer connection and one reader connection, each behind its own mutex (a libpq
// connection serves one thread at a time).

#include <mutex>
#include <string>

#include "server/jobs/job_store.h"
#include "server/storage/pg_connection.h"

namespace countershade::server {

class PgJobStore final : public JobStore {
 public:
  /// Connects twice and migrates the schema; throws pg::PgError.
  explicit PgJobStore(const std::string& url);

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
  pg::Connection writer_;
  std::mutex read_mutex_;
  pg::Connection reader_;
};

}  // namespace countershade::server
