#include "engine/base/sqlite_database.h"

#include <sqlite3.h>

#include <utility>

namespace countershade::sqlite {
namespace {

std::string describe(int code, const std::string& message, const std::string& sql) {
  std::string text =
      "sqlite: " + message + " (" + sqlite3_errstr(code) + ", code " + std::to_string(code) + ")";
  if (!sql.empty()) text += " in: " + sql;
  return text;
}

// The connection's message when there is one, else the generic text of the code (the
// connection may not exist, e.g. when open itself failed).
std::string message_of(sqlite3* db, int code) {
  if (db != nullptr && sqlite3_extended_errcode(db) == code) return sqlite3_errmsg(db);
  return sqlite3_errstr(code);
}

const char* synchronous_pragma(Synchronous mode) {
  switch (mode) {
    case Synchronous::off:
      return "PRAGMA synchronous=OFF";
    case Synchronous::normal:
      return "PRAGMA synchronous=NORMAL";
    case Synchronous::full:
      break;
  }
  return "PRAGMA synchronous=FULL";
}

}  // namespace

SqliteError::SqliteError(int code, std::string message, std::string sql)
    : Error(describe(code, message, sql)),
      code_(code),
      message_(std::move(message)),
      sql_(std::move(sql)) {}

bool SqliteError::is_disk_full() const {
  return primary_code() == SQLITE_FULL;
}

// ---- Statement ----------------------------------------------------------------------------

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db), sql_(sql) {
  const char* tail = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql_.data(), static_cast<int>(sql_.size()), &stmt_, &tail);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt_);
    stmt_ = nullptr;
    throw SqliteError(sqlite3_extended_errcode(db_), message_of(db_, sqlite3_extended_errcode(db_)),
                      sql_);
  }
  if (stmt_ == nullptr) throw SqliteError(SQLITE_MISUSE, "empty statement", sql_);
  // Only one statement per Statement: trailing SQL would be silently ignored otherwise.
  for (; tail != nullptr && *tail != '\0'; ++tail) {
    if (*tail != ' ' && *tail != '\n' && *tail != '\t' && *tail != '\r' && *tail != ';') {
      sqlite3_finalize(stmt_);
      stmt_ = nullptr;
      throw SqliteError(SQLITE_MISUSE, "more than one statement (use Database::execute)", sql_);
    }
  }
}

Statement::~Statement() {
  sqlite3_finalize(stmt_);
}

Statement::Statement(Statement&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)),
      stmt_(std::exchange(other.stmt_, nullptr)),
      sql_(std::move(other.sql_)) {}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    sqlite3_finalize(stmt_);
    db_ = std::exchange(other.db_, nullptr);
    stmt_ = std::exchange(other.stmt_, nullptr);
    sql_ = std::move(other.sql_);
  }
  return *this;
}

void Statement::fail(int code) const {
  const int extended = db_ != nullptr ? sqlite3_extended_errcode(db_) : code;
  // sqlite3_step reports the primary code; the connection holds the extended one.
  const int reported = (extended & 0xff) == (code & 0xff) ? extended : code;
  throw SqliteError(reported, message_of(db_, reported), sql_);
}

Statement& Statement::bind(int index, std::int64_t value) {
  if (const int rc = sqlite3_bind_int64(stmt_, index, value); rc != SQLITE_OK) fail(rc);
  return *this;
}

Statement& Statement::bind(int index, double value) {
  if (const int rc = sqlite3_bind_double(stmt_, index, value); rc != SQLITE_OK) fail(rc);
  return *this;
}

Statement& Statement::bind(int index, std::string_view text) {
  const int rc =
      sqlite3_bind_text64(stmt_, index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  if (rc != SQLITE_OK) fail(rc);
  return *this;
}

Statement& Statement::bind(int index, std::span<const std::byte> blob) {
  // A zero-length blob must still be a blob, not NULL: SQLite needs a non-null pointer for that.
  static const std::byte empty{};
  const void* data = blob.empty() ? &empty : blob.data();
  if (const int rc = sqlite3_bind_blob64(stmt_, index, data, blob.size(), SQLITE_TRANSIENT);
      rc != SQLITE_OK) {
    fail(rc);
  }
  return *this;
}

Statement& Statement::bind(int index, std::nullptr_t) {
  if (const int rc = sqlite3_bind_null(stmt_, index); rc != SQLITE_OK) fail(rc);
  return *this;
}

int Statement::parameter_index(std::string_view name) const {
  const std::string key(name);
  const int index = sqlite3_bind_parameter_index(stmt_, key.c_str());
  if (index == 0) throw SqliteError(SQLITE_RANGE, "no parameter named " + key, sql_);
  return index;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  // Reset so the statement is usable again after the caller handles the error.
  sqlite3_reset(stmt_);
  fail(rc);
}

int Statement::run() {
  while (step()) {
  }
  const int changed = sqlite3_changes(db_);
  sqlite3_reset(stmt_);
  return changed;
}

void Statement::reset() {
  sqlite3_reset(stmt_);
}

void Statement::clear_bindings() {
  sqlite3_clear_bindings(stmt_);
}

int Statement::column_count() const {
  return sqlite3_column_count(stmt_);
}

bool Statement::is_null(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}

std::int64_t Statement::column_int64(int column) const {
  return sqlite3_column_int64(stmt_, column);
}

double Statement::column_double(int column) const {
  return sqlite3_column_double(stmt_, column);
}

std::string_view Statement::column_text_view(int column) const {
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
  if (text == nullptr) return {};
  return {text, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column))};
}

std::vector<std::byte> Statement::column_blob(int column) const {
  const auto* data = static_cast<const std::byte*>(sqlite3_column_blob(stmt_, column));
  const auto size = static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column));
  if (data == nullptr) return {};
  return {data, data + size};
}

std::optional<std::int64_t> Statement::column_optional_int64(int column) const {
  if (is_null(column)) return std::nullopt;
  return column_int64(column);
}

std::optional<double> Statement::column_optional_double(int column) const {
  if (is_null(column)) return std::nullopt;
  return column_double(column);
}

std::optional<std::string> Statement::column_optional_text(int column) const {
  if (is_null(column)) return std::nullopt;
  return column_text(column);
}

// ---- Database -----------------------------------------------------------------------------

Database::Database(const std::filesystem::path& file, const DatabaseOptions& options)
    : file_(file) {
  int flags = options.read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
  if (options.create && !options.read_only) flags |= SQLITE_OPEN_CREATE;
  // The caller serialises use of one connection, so SQLite's per-connection mutex is redundant.
  flags |= SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(file.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw SqliteError(rc, message + ": " + file.string(), "");
  }
  sqlite3_extended_result_codes(db_, 1);
  try {
    sqlite3_busy_timeout(db_, static_cast<int>(options.busy_timeout.count()));
    if (!options.read_only) {
      Statement wal(db_, "PRAGMA journal_mode=WAL");
      const std::string mode = wal.step() ? wal.column_text(0) : std::string();
      if (mode != "wal") {
        throw SqliteError(SQLITE_ERROR,
                          "WAL mode refused (journal_mode is '" + mode + "'): " + file.string(),
                          wal.sql());
      }
    }
    execute(synchronous_pragma(options.synchronous));
    execute(options.foreign_keys ? "PRAGMA foreign_keys=ON" : "PRAGMA foreign_keys=OFF");
  } catch (...) {
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw;
  }
}

Database::~Database() {
  // close_v2 defers the close until every statement is finalised, so order of destruction
  // between a Database and its Statements cannot leak or crash.
  sqlite3_close_v2(db_);
}

Database::Database(Database&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), file_(std::move(other.file_)) {}

Database& Database::operator=(Database&& other) noexcept {
  if (this != &other) {
    sqlite3_close_v2(db_);
    db_ = std::exchange(other.db_, nullptr);
    file_ = std::move(other.file_);
  }
  return *this;
}

void Database::execute(std::string_view sql) {
  const std::string text(sql);
  char* error = nullptr;
  const int rc = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &error);
  if (rc != SQLITE_OK) {
    std::string message = error != nullptr ? error : sqlite3_errstr(rc);
    sqlite3_free(error);
    throw SqliteError(sqlite3_extended_errcode(db_), std::move(message), text);
  }
}

std::int64_t Database::last_insert_rowid() const {
  return sqlite3_last_insert_rowid(db_);
}

int Database::changes() const {
  return sqlite3_changes(db_);
}

bool Database::in_transaction() const {
  return sqlite3_get_autocommit(db_) == 0;
}

// ---- Transaction --------------------------------------------------------------------------

Transaction::Transaction(Database& db, Mode mode) : db_(db) {
  switch (mode) {
    case Mode::deferred:
      db_.execute("BEGIN DEFERRED");
      break;
    case Mode::immediate:
      db_.execute("BEGIN IMMEDIATE");
      break;
    case Mode::exclusive:
      db_.execute("BEGIN EXCLUSIVE");
      break;
  }
}

Transaction::~Transaction() {
  if (!open_) return;
  // A destructor cannot throw; SQLite may already have rolled back on its own (e.g. after
  // SQLITE_FULL), in which case there is nothing left to undo.
  if (db_.in_transaction()) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  if (!open_) throw SqliteError(SQLITE_MISUSE, "transaction already finished", "COMMIT");
  db_.execute("COMMIT");
  open_ = false;
}

void Transaction::rollback() {
  if (!open_) return;
  open_ = false;
  if (db_.in_transaction()) db_.execute("ROLLBACK");
}

// ---- Schema versions ----------------------------------------------------------------------

int apply_migrations(Database& db, std::string_view component,
                     std::span<const std::string_view> steps) {
  db.execute(
      "CREATE TABLE IF NOT EXISTS schema_versions ("
      " component TEXT PRIMARY KEY NOT NULL,"
      " version INTEGER NOT NULL)");
  const int target = static_cast<int>(steps.size());
  for (;;) {
    Transaction transaction(db);
    auto query = db.prepare("SELECT version FROM schema_versions WHERE component = ?1");
    query.bind(1, component);
    const int version = query.step() ? query.column_int(0) : 0;
    query.reset();
    if (version > target) {
      throw SqliteError(SQLITE_ERROR,
                        "schema of '" + std::string(component) + "' is at version " +
                            std::to_string(version) + ", newer than this program's " +
                            std::to_string(target),
                        query.sql());
    }
    if (version == target) {
      transaction.commit();
      return version;
    }
    db.execute(steps[static_cast<std::size_t>(version)]);
    db.prepare(
          "INSERT INTO schema_versions (component, version) VALUES (?1, ?2)"
          " ON CONFLICT(component) DO UPDATE SET version = excluded.version")
        .bind_all(component, version + 1)
        .run();
    transaction.commit();
  }
}

}  // namespace countershade::sqlite
