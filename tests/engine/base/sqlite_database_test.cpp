#include "engine/base/sqlite_database.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <string>

#include "support/test_dirs.h"

namespace cs = countershade::sqlite;
namespace fs = std::filesystem;

namespace {

using SqliteDatabaseTest = countershade::testing::TempDirTest;

TEST_F(SqliteDatabaseTest, OpensInWalModeWithFullSync) {
  cs::Database db(dir_ / "a.db");
  auto mode = db.prepare("PRAGMA journal_mode");
  ASSERT_TRUE(mode.step());
  EXPECT_EQ(mode.column_text(0), "wal");
  auto sync = db.prepare("PRAGMA synchronous");
  ASSERT_TRUE(sync.step());
  EXPECT_EQ(sync.column_int(0), 2);  // FULL
}

TEST_F(SqliteDatabaseTest, TypedBindAndColumns) {
  cs::Database db(dir_ / "a.db");
  db.execute("CREATE TABLE t (i INTEGER, d REAL, s TEXT, b BLOB, n TEXT)");
  const std::byte blob[] = {std::byte{0}, std::byte{0xff}, std::byte{7}};
  std::optional<std::string> none;
  db.prepare("INSERT INTO t VALUES (?1, ?2, ?3, ?4, ?5)")
      .bind_all(std::int64_t{1} << 40, 2.5, std::string("h\0i", 3),
                std::span<const std::byte>(blob), none)
      .run();
  EXPECT_EQ(db.last_insert_rowid(), 1);
  auto q = db.prepare("SELECT i, d, s, b, n FROM t");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.column_int64(0), std::int64_t{1} << 40);
  EXPECT_DOUBLE_EQ(q.column_double(1), 2.5);
  EXPECT_EQ(q.column_text(2), std::string("h\0i", 3));
  EXPECT_EQ(q.column_blob(3), std::vector<std::byte>(std::begin(blob), std::end(blob)));
  EXPECT_TRUE(q.is_null(4));
  EXPECT_FALSE(q.column_optional_text(4).has_value());
  EXPECT_FALSE(q.step());
}

TEST_F(SqliteDatabaseTest, NamedParameters) {
  cs::Database db(dir_ / "a.db");
  db.execute("CREATE TABLE t (k TEXT, v INTEGER)");
  db.prepare("INSERT INTO t VALUES (:k, :v)").bind(":k", "key").bind(":v", 5).run();
  auto q = db.prepare("SELECT v FROM t WHERE k = :k");
  q.bind(":k", std::string("key"));
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.column_int(0), 5);
  EXPECT_THROW(q.bind(":missing", 1), cs::SqliteError);
}

TEST_F(SqliteDatabaseTest, ErrorsCarryMessageCodeAndSql) {
  cs::Database db(dir_ / "a.db");
  try {
    db.prepare("SELEC 1");
    FAIL() << "expected an error";
  } catch (const cs::SqliteError& e) {
    EXPECT_EQ(e.sql(), "SELEC 1");
    EXPECT_NE(std::string(e.what()).find("syntax error"), std::string::npos) << e.what();
    EXPECT_EQ(e.primary_code(), SQLITE_ERROR);
  }
  db.execute("CREATE TABLE u (k TEXT PRIMARY KEY)");
  auto insert = db.prepare("INSERT INTO u VALUES (?1)");
  insert.bind(1, "x").run();
  try {
    insert.bind(1, "x").run();
    FAIL() << "expected a constraint error";
  } catch (const cs::SqliteError& e) {
    EXPECT_EQ(e.code(), SQLITE_CONSTRAINT_PRIMARYKEY);
    EXPECT_NE(e.sql().find("INSERT INTO u"), std::string::npos);
  }
  // The statement is usable again after the failure.
  EXPECT_EQ(insert.bind(1, "y").run(), 1);
  EXPECT_THROW(db.prepare("SELECT 1; SELECT 2"), cs::SqliteError);
}

TEST_F(SqliteDatabaseTest, AFullDatabaseSaysSoAndKeepsWhatWasCommitted) {
  cs::Database db(dir_ / "a.db");
  db.execute("CREATE TABLE t (b BLOB)");
  db.prepare("INSERT INTO t VALUES (zeroblob(100))").run();
  // No page beyond the ones the file has: what disk full looks like to SQLite.
  auto pages = db.prepare("PRAGMA page_count");
  ASSERT_TRUE(pages.step());
  db.execute("PRAGMA max_page_count = " + std::to_string(pages.column_int64(0)));
  try {
    cs::Transaction transaction(db);
    db.prepare("INSERT INTO t VALUES (zeroblob(1000000))").run();
    transaction.commit();
    FAIL() << "expected SQLITE_FULL";
  } catch (const cs::SqliteError& e) {
    EXPECT_TRUE(e.is_disk_full()) << e.what();
  }
  auto count = db.prepare("SELECT COUNT(*) FROM t");
  ASSERT_TRUE(count.step());
  EXPECT_EQ(count.column_int(0), 1);
  try {
    db.prepare("SELEC 1");
  } catch (const cs::SqliteError& e) {
    EXPECT_FALSE(e.is_disk_full());
  }
}

TEST_F(SqliteDatabaseTest, TransactionRollsBackUnlessCommitted) {
  cs::Database db(dir_ / "a.db");
  db.execute("CREATE TABLE t (v INTEGER)");
  {
    cs::Transaction tx(db);
    db.prepare("INSERT INTO t VALUES (1)").run();
  }
  {
    cs::Transaction tx(db);
    db.prepare("INSERT INTO t VALUES (2)").run();
    tx.commit();
  }
  EXPECT_FALSE(db.in_transaction());
  auto q = db.prepare("SELECT group_concat(v) FROM t");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.column_text(0), "2");
}

TEST_F(SqliteDatabaseTest, CommittedDataIsSeenByAnotherConnection) {
  cs::Database writer(dir_ / "a.db");
  writer.execute("CREATE TABLE t (v INTEGER)");
  cs::Database reader(dir_ / "a.db");
  {
    cs::Transaction tx(writer);
    writer.prepare("INSERT INTO t VALUES (42)").run();
    auto before = reader.prepare("SELECT count(*) FROM t");
    ASSERT_TRUE(before.step());
    EXPECT_EQ(before.column_int(0), 0);  // WAL: the reader sees the last commit, not ours
    tx.commit();
  }
  auto after = reader.prepare("SELECT count(*) FROM t");
  ASSERT_TRUE(after.step());
  EXPECT_EQ(after.column_int(0), 1);
}

TEST_F(SqliteDatabaseTest, BusyWriterTimesOutWithBusyError) {
  cs::Database first(dir_ / "a.db");
  first.execute("CREATE TABLE t (v INTEGER)");
  cs::DatabaseOptions quick;
  quick.busy_timeout = std::chrono::milliseconds(50);
  cs::Database second(dir_ / "a.db", quick);
  cs::Transaction holding(first);
  try {
    cs::Transaction blocked(second);
    FAIL() << "expected SQLITE_BUSY";
  } catch (const cs::SqliteError& e) {
    EXPECT_EQ(e.primary_code(), SQLITE_BUSY);
  }
}

TEST_F(SqliteDatabaseTest, MigrationsArePerComponentAndIdempotent) {
  const std::string_view printer_steps[] = {"CREATE TABLE p1 (v INTEGER)",
                                            "ALTER TABLE p1 ADD COLUMN w TEXT"};
  const std::string_view server_steps[] = {"CREATE TABLE s1 (v INTEGER)"};
  {
    cs::Database db(dir_ / "a.db");
    EXPECT_EQ(cs::apply_migrations(db, "printer", std::span(printer_steps).first(1)), 1);
    EXPECT_EQ(cs::apply_migrations(db, "server", server_steps), 1);
  }
  cs::Database db(dir_ / "a.db");
  EXPECT_EQ(cs::apply_migrations(db, "printer", printer_steps), 2);
  EXPECT_EQ(cs::apply_migrations(db, "printer", printer_steps), 2);
  db.prepare("INSERT INTO p1 (v, w) VALUES (1, 'x')").run();
  // A program that knows fewer steps than the file has must not run on it.
  EXPECT_THROW(cs::apply_migrations(db, "printer", std::span(printer_steps).first(1)),
               cs::SqliteError);
}

TEST_F(SqliteDatabaseTest, OpenFailureNamesTheFile) {
  cs::DatabaseOptions no_create;
  no_create.create = false;
  try {
    cs::Database db(dir_ / "missing.db", no_create);
    FAIL() << "expected an error";
  } catch (const cs::SqliteError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.db"), std::string::npos) << e.what();
  }
}

}  // namespace
