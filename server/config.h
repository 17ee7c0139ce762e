#pragma once
// The server's settings: built-in defaults, then a JSON config file, then command-line flags.
// Durations carry their unit in the name; sizes are bytes. Unknown keys are an error, so a
// typo in a config file never silently falls back to a default.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "printer/printer_config.h"

namespace countershade::server {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a node of the service does (issue 17). With a store shared by nodes (PostgreSQL) the
/// roles may be split: api nodes take uploads and serve everything but run no job, worker
/// nodes run jobs only (and answer /healthz and /metrics, to be monitored). The SQLite store
/// is one machine's: only `all` runs with it.
enum class ServerRole { all, api, worker };

std::string_view to_string(ServerRole role);

struct ServerConfig {
  std::string listen_host = "127.0.0.1";
  std::uint16_t listen_port = 8080;  // 0 = any free port (tests)
  std::filesystem::path data_dir = "./var";
  std::filesystem::path www_dir;  // the web page's files; empty: installed copy or source tree
  // Where jobs are kept (server/jobs/open_job_store.h): "sqlite", countershade.db in data_dir,
  // or a postgresql:// URL of a database that several nodes share.
  std::string store = "sqlite";
  ServerRole role = ServerRole::all;
  // A worker's hold on a job of a shared store (store_worker.h): a run that has not renewed
  // its lease for `lease` loses the job to another node; it renews every `heartbeat`, which is
  // also how soon a cancel asked on another node reaches it.
  std::chrono::seconds lease{30};
  std::chrono::seconds heartbeat{5};
  int workers = 1;                  // jobs run at once
  int engine_threads = 0;           // threads per job; 0 = all hardware threads
  int io_threads = 2;               // Beast sessions
  int worker_nice = 10;             // nice value of job threads: status calls keep the CPU first
  std::size_t queue_capacity = 64;  // queued jobs before POST answers 503
  std::uint64_t upload_limit_bytes = 1ull << 30;
  std::size_t request_body_limit_bytes = 64 * 1024;  // every request but an upload
  // Bundles (a textured scan's files): file parts of one multipart upload, and a ZIP's limits,
  // checked on its central directory before anything is unpacked (zip_upload.h).
  std::size_t upload_file_limit = 100;
  std::size_t zip_entry_limit = 1000;
  std::uint64_t zip_unpacked_limit_bytes = 2ull << 30;
  std::uint64_t zip_ratio_limit = 200;            // an entry's unpacked bytes per compressed byte
  std::vector<std::string> tokens;                // empty: no auth (loopback only)
  std::chrono::seconds header_timeout{30};        // to receive a request's header
  std::chrono::seconds idle_timeout{60};          // keep-alive connection without a request
  std::chrono::seconds upload_stall_timeout{60};  // an upload without any byte arriving
  std::chrono::seconds retry_after{30};           // told to clients on 503
  std::chrono::seconds sse_heartbeat{15};         // comment lines on an idle event stream
  std::chrono::seconds drain_timeout{10};         // on stop: for downloads and streams to finish
  // Hostile clients (README, "Security"): a connection past max_connections is answered 503
  // and closed; a header over header_limit_bytes (request line included) or with more than
  // max_header_fields fields is answered 431.
  std::size_t max_connections = 256;
  std::size_t header_limit_bytes = 16 * 1024;
  std::size_t max_header_fields = 100;
  // Running for years (README, "Operations"): every retention_interval, finished jobs older
  // than retention_age are removed, then the oldest finished while all jobs' files exceed
  // retention_budget_bytes; 0 turns either rule off. A job that is queued, running or waiting
  // to print is never removed. An upload that would leave less than free_space_reserve_bytes
  // free on the data dir's file system is answered 507 from its headers (0: no such check).
  std::chrono::seconds retention_age{0};
  std::uint64_t retention_budget_bytes = 0;
  std::chrono::seconds retention_interval{600};
  std::uint64_t free_space_reserve_bytes = 512ull << 20;
  // Printing (README, "Printing"): an auto-print the spool cannot take (full, its printer not
  // configured, refusing) is tried again auto_print_retry_initial later, the wait doubling up
  // to auto_print_retry_max, until it is spooled. spool_capacity entries pending or sending
  // over all printers fill the spool.
  std::chrono::seconds auto_print_retry_initial{5};
  std::chrono::seconds auto_print_retry_max{600};
  std::size_t spool_capacity = 1000;
  // For the spooler: the config file's "printers", then each --printer NAME=URI (same name
  // replaces).
  std::vector<printer::PrinterConfig> printers;
  // The config file's own printer profiles ("profiles", printer/printer_config.h), which its
  // printers' "model" may name; jobs may name them as printer_model.
  std::vector<PrinterProfile> printer_profiles;

  bool auth_required() const { return !tokens.empty(); }
};

/// Applies the keys of a config document (see deploy/countershade-server.example.json).
void apply_config_json(ServerConfig& config, const nlohmann::json& json);
/// Reads and applies a config file; throws ConfigError naming the file and the key.
void apply_config_file(ServerConfig& config, const std::filesystem::path& file);
/// Defaults, then --config FILE, then the other flags (--listen HOST:PORT, --data-dir DIR,
/// --workers N, --token T, --www-dir DIR, --store sqlite|URL, --role all|api|worker); then checks:
/// a non-loopback listen address requires tokens.
ServerConfig config_from_command_line(int argc, const char* const argv[]);
/// Throws ConfigError naming `store` unless it is "sqlite" or a postgresql:// URL that libpq
/// can parse (nothing is connected).
void check_store(const std::string& store);
/// Throws ConfigError naming `role` unless it is all, api or worker.
ServerRole role_from_string(const std::string& text);
/// Throws ConfigError when the settings cannot work together.
void validate(const ServerConfig& config);

/// "127.0.0.1:8080", "[::1]:0", "0.0.0.0:80" into host and port.
void parse_listen(const std::string& text, std::string& host, std::uint16_t& port);
bool is_loopback(const std::string& host);

}  // namespace countershade::server
