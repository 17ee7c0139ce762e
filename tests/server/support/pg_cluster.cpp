#include "support/pg_cluster.h"

#include <fcntl.h>
#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "server/storage/pg_connection.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;

fs::path pg_bin() {
  if (const char* bin = std::getenv("COUNTERSHADE_PG_BIN")) return bin;
  return "/usr/lib/postgresql/15/bin";
}

bool has_binaries(const fs::path& bin) {
  return fs::exists(bin / "initdb") && fs::exists(bin / "pg_ctl") && fs::exists(bin / "postgres");
}

// A port nobody listens on now: the kernel's pick for port 0, released again. Another process
// could take it before the server binds it; the server then fails to start and says so.
std::uint16_t free_loopback_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("pg_cluster: socket() failed");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    ::close(fd);
    throw std::runtime_error("pg_cluster: no free loopback port");
  }
  ::close(fd);
  return ntohs(address.sin_port);
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// initdb and the server refuse to run as root: under root, the folder goes to `postgres` and
// the commands run as that user.
std::string as_cluster_user(const std::string& command) {
  if (::geteuid() != 0) return command;
  return "runuser -u postgres -- " + command;
}

void give_to_cluster_user(const fs::path& dir) {
  if (::geteuid() != 0) return;
  const passwd* user = ::getpwnam("postgres");
  if (user == nullptr) throw std::runtime_error("pg_cluster: running as root, no user postgres");
  if (::chown(dir.c_str(), user->pw_uid, user->pw_gid) != 0) {
    throw std::runtime_error("pg_cluster: cannot chown " + dir.string());
  }
}

// The server outlives the commands that start it, and would keep every descriptor this process
// inherited: `flock LOCK ctest` hands down the lock's, and a postmaster left over by a crashed
// test then holds the build lock for good. None of them is the server's business.
void keep_inherited_descriptors_from_children() {
  for (const auto& entry : fs::directory_iterator("/proc/self/fd")) {
    const int fd = std::stoi(entry.path().filename().string());
    if (fd > 2) ::fcntl(fd, F_SETFD, ::fcntl(fd, F_GETFD) | FD_CLOEXEC);
  }
}

void run(const std::string& command, const fs::path& log) {
  const std::string line = as_cluster_user(command) + " >>" + log.string() + " 2>&1";
  if (std::system(line.c_str()) != 0) {
    throw std::runtime_error("pg_cluster: failed: " + command + "\n" + read_text(log));
  }
}

std::unique_ptr<PgCluster>& instance() {
  static std::unique_ptr<PgCluster> cluster;
  return cluster;
}

}  // namespace

PgCluster* PgCluster::shared() {
  auto& cluster = instance();
  if (!cluster && has_binaries(pg_bin())) cluster.reset(new PgCluster(pg_bin()));
  return cluster.get();
}

std::string PgCluster::missing_reason() {
  return "PostgreSQL's server binaries (initdb, pg_ctl, postgres) are not in " + pg_bin().string() +
         " (Debian: apt-get install postgresql-15, or set COUNTERSHADE_PG_BIN)";
}

PgCluster::PgCluster(const fs::path& bin) : bin_(bin) {
  std::string pattern = (fs::temp_directory_path() / "cs-pg-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("pg_cluster: mkdtemp");
  dir_ = pattern;
  give_to_cluster_user(dir_);
  keep_inherited_descriptors_from_children();
  port_ = free_loopback_port();
  const auto log = dir_ / "setup.log";
  // No fsync anywhere: the cluster is thrown away, and durability is not what these tests
  // measure. Trust on loopback only; the socket lives in the folder, not /var/run.
  run((bin_ / "initdb").string() + " -D " + (dir_ / "data").string() +
          " -U postgres --auth=trust -E UTF8 --no-sync --no-instructions",
      log);
  start();
}

void PgCluster::start() {
  run((bin_ / "pg_ctl").string() + " -D " + (dir_ / "data").string() + " -l " +
          (dir_ / "server.log").string() + " -w -t 60 -o \"-p " + std::to_string(port_) + " -k " +
          dir_.string() +
          " -c listen_addresses=127.0.0.1 -c fsync=off -c synchronous_commit=off"
          " -c full_page_writes=off\" start",
      dir_ / "setup.log");
}

void PgCluster::stop() {
  run((bin_ / "pg_ctl").string() + " -D " + (dir_ / "data").string() + " -m fast -w stop",
      dir_ / "setup.log");
}

PgCluster::~PgCluster() {
  const std::string stop =
      as_cluster_user((bin_ / "pg_ctl").string() + " -D " + (dir_ / "data").string() +
                      " -m immediate -w stop >/dev/null 2>&1");
  (void)std::system(stop.c_str());
  std::error_code ignored;
  fs::remove_all(dir_, ignored);
}

std::string PgCluster::url() const {
  return "postgresql://postgres@127.0.0.1:" + std::to_string(port_) + "/postgres";
}

std::string PgCluster::fresh_schema_url() {
  const std::string schema = "test_" + std::to_string(++schemas_);
  pg::Connection connection(url());
  connection.execute("CREATE SCHEMA " + schema);
  // libpq decodes the URI's query: "options=-csearch_path=SCHEMA" for every session.
  return url() + "?options=-csearch_path%3D" + schema;
}

}  // namespace countershade::testing
