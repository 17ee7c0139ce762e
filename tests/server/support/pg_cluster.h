#pragma once
// A throwaway PostgreSQL 15 cluster for the store tests: initdb and pg_ctl (Debian's
// postgresql-15, /usr/lib/postgresql/15/bin, or COUNTERSHADE_PG_BIN) in a fresh temporary
// folder, listening on a free loopback port; run as the `postgres` user when the tests run as
// root (initdb refuses root). One cluster per test process, started on first use and stopped
// and removed at exit; each test takes a fresh schema of it, so tests never see each other's
// rows.

#include <cstdint>
#include <filesystem>
#include <string>

namespace countershade::testing {

class PgCluster {
 public:
  /// The process's cluster, started on first use; nullptr when PostgreSQL's binaries are
  /// missing (missing_reason() says which). Throws when they are there but the cluster does
  /// not start (with initdb's or the server's log).
  static PgCluster* shared();
  static std::string missing_reason();

  /// A URL whose search_path is a new, empty schema (named after a counter), so that the
  /// store's tables are created fresh in it.
  std::string fresh_schema_url();
  /// The cluster's own database, no schema chosen.
  std::string url() const;
  std::uint16_t port() const { return port_; }
  /// Stops the server (fast: connections are cut) and starts it again on the same port and
  /// data, for outage tests. Connections open before fail their next statement, then reconnect.
  void stop();
  void start();

  ~PgCluster();
  PgCluster(const PgCluster&) = delete;
  PgCluster& operator=(const PgCluster&) = delete;

 private:
  explicit PgCluster(const std::filesystem::path& bin);

  std::filesystem::path bin_;
  std::filesystem::path dir_;
  std::uint16_t port_ = 0;
  int schemas_ = 0;
};

}  // namespace countershade::testing
