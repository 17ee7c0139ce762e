#pragma once
// RAII over SQLite (libsqlite3): a connection, prepared statements with typed bind/step/column,
// a transaction guard and per-component schema versions. Shared by the spooler (printer/) and
// the job store (server/): both open their own Database on the same file and own their tables.
//
// Durability: the file is opened in WAL mode with synchronous=FULL, so a committed transaction
// survives a crash *and* a power cut (WAL with NORMAL only survives a process crash: the last
// commits may roll back on power loss). A spooler that acknowledges a print, or a server that
// answers 201, must not lose it, so FULL is the default; Options::synchronous can relax it.
//
// Concurrency: a Database is one connection and must be used by one thread at a time (the owner
// serialises, e.g. with a mutex). Other threads or processes open their own connection on the
// same file; WAL lets readers run beside one writer, and busy_timeout makes a writer wait for
// the lock instead of failing at once. Write transactions use BEGIN IMMEDIATE, so the write
// lock is taken up front and a transaction never fails half-way with SQLITE_BUSY on upgrade.
//
// Errors: every failure throws SqliteError carrying SQLite's (extended) result code, its
// message and the SQL text involved.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "engine/base/errors.h"

struct sqlite3;
struct sqlite3_stmt;

namespace countershade::sqlite {

/// A SQLite call failed. code() is the extended result code (SQLITE_BUSY, SQLITE_CONSTRAINT_...,
/// SQLITE_FULL, ...); sql() the statement text, empty when the failure was not about one.
class SqliteError : public Error {
 public:
  SqliteError(int code, std::string message, std::string sql);
  int code() const { return code_; }
  /// The primary result code (code() & 0xff), e.g. SQLITE_CONSTRAINT for any constraint.
  int primary_code() const { return code_ & 0xff; }
  /// No room left on the database's disk (SQLITE_FULL); the statement's transaction is undone.
  bool is_disk_full() const;
  const std::string& message() const { return message_; }
  const std::string& sql() const { return sql_; }

 private:
  int code_;
  std::string message_;
  std::string sql_;
};

/// A prepared statement. Parameter indexes are 1-based (as in SQL's ?1), column indexes
/// 0-based (as in sqlite3_column_*). Move-only; finalised in the destructor.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Binding. Text is copied by SQLite (SQLITE_TRANSIENT), so the argument may go away after the
  // call. std::nullopt / nullptr bind NULL; an optional binds its value or NULL.
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, bool value) { return bind(index, value ? 1 : 0); }
  Statement& bind(int index, double value);
  Statement& bind(int index, std::string_view text);
  Statement& bind(int index, const char* text) { return bind(index, std::string_view(text)); }
  Statement& bind(int index, const std::string& text) {
    return bind(index, std::string_view(text));
  }
  Statement& bind(int index, std::span<const std::byte> blob);
  Statement& bind(int index, std::nullptr_t);
  Statement& bind(int index, std::nullopt_t) { return bind(index, nullptr); }
  template <typename T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bind(index, nullptr);
  }
  /// Named parameter (":name", "@name" or "$name", spelled as in the SQL); throws if unknown.
  template <typename T>
  Statement& bind(std::string_view name, const T& value) {
    return bind(parameter_index(name), value);
  }
  /// Binds ?1, ?2, ... in order.
  template <typename... T>
  Statement& bind_all(const T&... values) {
    int index = 0;
    (bind(++index, values), ...);
    return *this;
  }
  int parameter_index(std::string_view name) const;

  /// Advances: true when a row is available, false when done. Throws on error.
  bool step();
  /// Steps to completion, for statements without rows (INSERT, UPDATE, DDL), then resets so the
  /// statement can be bound and run again. Returns the number of rows changed.
  int run();
  /// Ready to step again from the start; bindings stay unless clear_bindings() is called.
  void reset();
  void clear_bindings();

  // Columns of the current row. Text and blobs are copied out; *_view variants stay valid only
  // until the next step(), reset() or destruction.
  int column_count() const;
  bool is_null(int column) const;
  std::int64_t column_int64(int column) const;
  int column_int(int column) const { return static_cast<int>(column_int64(column)); }
  double column_double(int column) const;
  std::string column_text(int column) const { return std::string(column_text_view(column)); }
  std::string_view column_text_view(int column) const;
  std::vector<std::byte> column_blob(int column) const;
  std::optional<std::int64_t> column_optional_int64(int column) const;
  std::optional<double> column_optional_double(int column) const;
  std::optional<std::string> column_optional_text(int column) const;

  const std::string& sql() const { return sql_; }
  sqlite3_stmt* handle() const { return stmt_; }

 private:
  [[noreturn]] void fail(int code) const;

  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

enum class Synchronous { off, normal, full };

struct DatabaseOptions {
  bool create = true;  // create the file (not its folder) if absent
  bool read_only = false;
  Synchronous synchronous = Synchronous::full;
  std::chrono::milliseconds busy_timeout{10'000};  // wait this long for another writer's lock
  bool foreign_keys = true;
};

/// One connection. Opening sets WAL, synchronous, busy_timeout and foreign_keys and verifies
/// that WAL took effect (it cannot on some network file systems: that is an error, not a
/// silent downgrade).
class Database {
 public:
  explicit Database(const std::filesystem::path& file, const DatabaseOptions& options = {});
  ~Database();
  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  /// Runs one or more ';'-separated statements without parameters or results (DDL, PRAGMA).
  void execute(std::string_view sql);
  Statement prepare(std::string_view sql) { return Statement(db_, sql); }

  std::int64_t last_insert_rowid() const;
  /// Rows changed by the last INSERT/UPDATE/DELETE on this connection.
  int changes() const;
  bool in_transaction() const;

  const std::filesystem::path& file() const { return file_; }
  sqlite3* handle() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
  std::filesystem::path file_;
};

/// A transaction, rolled back by the destructor unless commit() was called. Immediate (the
/// default) takes the write lock at BEGIN, waiting up to busy_timeout for it; deferred is for
/// read-only snapshots. Not nestable: SQLite has no nested BEGIN (use SAVEPOINTs directly).
class Transaction {
 public:
  enum class Mode { deferred, immediate, exclusive };
  explicit Transaction(Database& db, Mode mode = Mode::immediate);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void commit();
  /// Explicit rollback; the destructor does this quietly otherwise.
  void rollback();

 private:
  Database& db_;
  bool open_ = true;
};

/// Schema versions per component in a shared table `schema_versions(component, version)`, so
/// that several modules can keep their own tables in one file. Applies steps[v..] for a
/// component at version v, each in its own immediate transaction together with the version
/// bump; a crash between steps leaves a consistent, resumable state. Returns the new version.
/// Throws SqliteError if the file is at a newer version than the steps know (a downgrade).
int apply_migrations(Database& db, std::string_view component,
                     std::span<const std::string_view> steps);

}  // namespace countershade::sqlite
