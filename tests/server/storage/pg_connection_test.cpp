// The libpq wrapper (server/storage/) on the test run's throwaway cluster: typed errors with
// the SQLSTATE and the statement, the transaction guard, reconnection, migrations; and the
// `store` setting's checks, which need no server.
#include <gtest/gtest.h>

#include <poll.h>

#include <array>
#include <chrono>
#include <future>
#include <thread>

#include "server/config.h"
#include "server/jobs/open_job_store.h"
#include "server/storage/pg_connection.h"
#include "server/storage/pg_migrations.h"
#include "server/storage/pg_transaction.h"
#include "server/storage/pg_url.h"
#include "support/pg_cluster.h"

namespace countershade::pg {
namespace {

// Port 1 on loopback: nothing listens there, so a connection is refused at once.
const std::string kUnreachable = "postgresql://lab:secret@127.0.0.1:1/jobs?connect_timeout=2";

class PgConnectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (testing::PgCluster::shared() == nullptr) {
      GTEST_SKIP() << testing::PgCluster::missing_reason();
    }
    url_ = testing::PgCluster::shared()->fresh_schema_url();
  }
  std::string url_;
};

TEST_F(PgConnectionTest, AFailedStatementCarriesItsSqlstateAndText) {
  Connection connection(url_);
  try {
    connection.exec("SELECT * FROM no_such_table WHERE id = $1", {std::int64_t{1}});
    FAIL() << "expected a PgError";
  } catch (const PgError& e) {
    EXPECT_EQ(e.sqlstate(), "42P01");  // undefined_table
    EXPECT_EQ(e.sql(), "SELECT * FROM no_such_table WHERE id = $1");
    EXPECT_NE(std::string(e.what()).find("no_such_table"), std::string::npos);
    EXPECT_FALSE(e.is_connection_error());
  }
  connection.execute("CREATE TABLE t (k TEXT PRIMARY KEY, n BIGINT)");
  connection.exec("INSERT INTO t VALUES ($1, $2)", {"a", std::int64_t{5}});
  try {
    connection.exec("INSERT INTO t VALUES ($1, $2)", {"a", std::nullopt});
    FAIL() << "expected a PgError";
  } catch (const PgError& e) {
    EXPECT_TRUE(e.is_unique_violation());
  }
  const auto rows = connection.exec("SELECT k, n, NULL::text, true FROM t");
  ASSERT_EQ(rows.rows(), 1);
  EXPECT_EQ(rows.text(0, 0), "a");
  EXPECT_EQ(rows.int64(0, 1), 5);
  EXPECT_TRUE(rows.is_null(0, 2));
  EXPECT_FALSE(rows.optional_text(0, 2));
  EXPECT_TRUE(rows.boolean(0, 3));
  EXPECT_EQ(connection.exec("UPDATE t SET n = n + 1").affected_rows(), 1);
}

TEST_F(PgConnectionTest, ATransactionIsUndoneUnlessCommitted) {
  Connection connection(url_);
  connection.execute("CREATE TABLE t (n BIGINT)");
  {
    Transaction transaction(connection);
    connection.exec("INSERT INTO t VALUES (1)");
    EXPECT_TRUE(connection.in_transaction());
  }  // rolled back
  EXPECT_FALSE(connection.in_transaction());
  {
    Transaction transaction(connection);
    connection.exec("INSERT INTO t VALUES (2)");
    transaction.commit();
  }
  {
    // A statement failed: COMMIT would silently roll back, so the guard says it did not commit.
    Transaction transaction(connection);
    connection.exec("INSERT INTO t VALUES (3)");
    EXPECT_THROW(connection.exec("SELECT 1/0"), PgError);
    EXPECT_THROW(transaction.commit(), PgError);
  }
  const auto rows = connection.exec("SELECT n FROM t ORDER BY n");
  ASSERT_EQ(rows.rows(), 1);
  EXPECT_EQ(rows.int64(0, 0), 2);
}

/// Polls `condition` every 5 ms for up to 10 s.
template <typename Condition>
bool eventually(Condition condition) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

TEST_F(PgConnectionTest, ALostConnectionFailsItsStatementAndTheNextReconnects) {
  Connection connection(url_);
  Connection admin(url_);
  const auto pid = connection.exec("SELECT pg_backend_pid()").int64(0, 0);
  // Cut under a statement in flight: that statement fails, as a connection error.
  auto sleeping = std::async(std::launch::async, [&] {
    try {
      connection.exec("SELECT pg_sleep(30)");
      return std::string("it did not fail");
    } catch (const PgError& e) {
      return e.is_connection_error() ? std::string() : std::string(e.what());
    }
  });
  ASSERT_TRUE(eventually([&] {
    return admin
               .exec(
                   "SELECT count(*) FROM pg_stat_activity WHERE pid = $1::int AND"
                   " state = 'active' AND query LIKE '%pg_sleep%'",
                   {pid})
               .int64(0, 0) == 1;
  }));
  admin.exec("SELECT pg_terminate_backend($1::int)", {pid});
  EXPECT_EQ(sleeping.get(), "");
  EXPECT_EQ(connection.exec("SELECT 41 + 1").int64(0, 0), 42);
  // Inside a transaction it must not reconnect: the first half is gone on the server.
  Transaction transaction(connection);
  admin.exec("SELECT pg_terminate_backend($1::int)",
             {connection.exec("SELECT pg_backend_pid()").int64(0, 0)});
  EXPECT_THROW(connection.exec("SELECT 1"), PgError);
  EXPECT_THROW(connection.exec("SELECT 1"), PgError);
}

// An idle connection whose server hung up (a database restart ends every session) is replaced
// before its next statement, instead of failing it: nothing was in flight, nothing is lost.
TEST_F(PgConnectionTest, AnIdleConnectionTheServerHungUpOnReconnectsBeforeItsStatement) {
  Connection connection(url_);
  Connection admin(url_);
  const auto pid = connection.exec("SELECT pg_backend_pid()").int64(0, 0);
  admin.exec("SELECT pg_terminate_backend($1::int)", {pid});
  // Once the server's FIN is in (the premise), not before.
  ASSERT_TRUE(eventually([&] {
    pollfd fd{.fd = connection.socket(), .events = POLLRDHUP, .revents = 0};
    return ::poll(&fd, 1, 0) == 1;
  }));
  EXPECT_NE(connection.exec("SELECT pg_backend_pid()").int64(0, 0), pid);
  // The new session has the settings the first one had, not the server's defaults.
  EXPECT_EQ(connection.exec("SHOW client_min_messages").text(0, 0), "warning");
  EXPECT_EQ(connection.exec("SHOW TimeZone").text(0, 0), "UTC");
}

// A server that stops answering cannot hold a statement for the kernel's 15 minutes of TCP
// retries: our timeouts apply unless the URL sets its own, which win.
TEST_F(PgConnectionTest, TimeoutsDefaultUnlessTheUrlSetsThem) {
  Connection plain(url_);
  EXPECT_EQ(plain.option("connect_timeout"), "10");
  EXPECT_EQ(plain.option("keepalives_idle"), "10");
  EXPECT_EQ(plain.option("tcp_user_timeout"), "30000");
  const char separator = url_.find('?') == std::string::npos ? '?' : '&';
  Connection own(url_ + separator + "connect_timeout=3&tcp_user_timeout=5000");
  EXPECT_EQ(own.option("connect_timeout"), "3");
  EXPECT_EQ(own.option("tcp_user_timeout"), "5000");
  EXPECT_EQ(own.option("keepalives_count"), "3");
  EXPECT_EQ(own.exec("SELECT 1").int64(0, 0), 1);
}

TEST_F(PgConnectionTest, MigrationsRunOnceAndRefuseADowngrade) {
  Connection connection(url_);
  constexpr std::array<std::string_view, 2> steps = {"CREATE TABLE a (n BIGINT)",
                                                     "ALTER TABLE a ADD COLUMN m BIGINT"};
  EXPECT_EQ(apply_migrations(connection, "test", steps), 2);
  EXPECT_EQ(apply_migrations(connection, "test", steps), 2);  // nothing left to do
  connection.exec("INSERT INTO a (n, m) VALUES (1, 2)");
  try {
    apply_migrations(connection, "test", std::span(steps).first(1));
    FAIL() << "expected a downgrade to be refused";
  } catch (const PgError& e) {
    EXPECT_NE(std::string(e.what()).find("newer than this program's 1"), std::string::npos);
  }
}

TEST(PgStoreSetting, AnUnreachableServerIsAConfigErrorNamingTheSetting) {
  EXPECT_THROW(Connection{kUnreachable}, PgError);
  try {
    server::open_job_store(kUnreachable, std::filesystem::temp_directory_path());
    FAIL() << "expected a ConfigError";
  } catch (const server::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.starts_with("store: cannot connect to postgresql://lab:***@127.0.0.1:1"))
        << what;
    EXPECT_EQ(what.find("secret"), std::string::npos) << what;
  }
}

TEST(PgStoreSetting, OnlySqliteOrAPostgresqlUrlIsAccepted) {
  EXPECT_NO_THROW(server::check_store("sqlite"));
  EXPECT_NO_THROW(server::check_store("postgresql://lab@db.example:5432/jobs"));
  EXPECT_NO_THROW(server::check_store("postgres://db.example/jobs?sslmode=require"));
  EXPECT_THROW(server::check_store("mysql://db/jobs"), server::ConfigError);
  EXPECT_THROW(server::check_store("SQLite"), server::ConfigError);
  EXPECT_THROW(server::check_store("postgresql://db/jobs?no_such_option=1"), server::ConfigError);
  const char* argv[] = {"countershade-server", "--store", "redis://x"};
  try {
    server::config_from_command_line(3, argv);
    FAIL() << "expected a ConfigError";
  } catch (const server::ConfigError& e) {
    EXPECT_TRUE(std::string(e.what()).starts_with("store: ")) << e.what();
  }
}

TEST(PgStoreSetting, PasswordsAreRedacted) {
  EXPECT_EQ(redact_url("postgresql://lab:s3cr@t@db:5432/jobs"),
            "postgresql://lab:***@db:5432/jobs");
  EXPECT_EQ(redact_url("postgresql://lab@db/jobs"), "postgresql://lab@db/jobs");
  EXPECT_EQ(redact_url("postgresql://db:5432/jobs"), "postgresql://db:5432/jobs");
}

}  // namespace
}  // namespace countershade::pg
