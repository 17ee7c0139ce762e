#pragma once
// The error every PostgreSQL call of ours throws (libpq behind server/storage/): the SQLSTATE the
// server reported, its message and the SQL text involved, like sqlite::SqliteError for SQLite.

#include <string>
#include <string_view>

#include "engine/base/errors.h"

namespace countershade::pg {

/// A PostgreSQL call failed. sqlstate() is the five-character code ("23505" unique violation,
/// "53100" disk full, "08006" connection failure, ...); a failure that never reached the server
/// (no connection) carries the connection-exception class "08...". sql() is empty when the
/// failure was not about one statement (connecting).
class PgError : public Error {
 public:
  PgError(std::string sqlstate, std::string message, std::string sql);
  const std::string& sqlstate() const { return sqlstate_; }
  const std::string& message() const { return message_; }
  const std::string& sql() const { return sql_; }
  /// No room left on the server's disk (53100); the statement's transaction is undone.
  bool is_disk_full() const { return sqlstate_ == "53100"; }
  /// The connection failed or was lost (class 08): the statement may or may not have run.
  bool is_connection_error() const { return sqlstate_.starts_with("08"); }
  /// Another row has the same key (23505).
  bool is_unique_violation() const { return sqlstate_ == "23505"; }

 private:
  std::string sqlstate_;
  std::string message_;
  std::string sql_;
};

}  // namespace countershade::pg
