#pragma once
// One libpq connection to PostgreSQL, owned: statements with $1, $2 ... parameters sent apart
// from the SQL text (PQexecParams, text format both ways), results as pg::Result, and every
// failure as PgError with the SQLSTATE and the statement.
//
// Concurrency: one connection serves one thread at a time (libpq's rule); the owner serialises,
// e.g. with a mutex, and other threads or nodes open their own.
//
// A lost connection (the server restarted, the network dropped) fails the statement in flight
// with a class-08 PgError; the next statement outside a transaction reconnects first, so a
// long-lived store recovers without being rebuilt. Inside a transaction it does not: the work
// of the transaction is gone, and the caller's guard must see the failure.

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/storage/pg_error.h"
#include "server/storage/pg_result.h"

struct pg_conn;

namespace countershade::pg {

/// A statement parameter in text format; std::nullopt is SQL NULL.
class Param {
 public:
  Param(std::int64_t value) : text_(std::to_string(value)) {}  // NOLINT: implicit by design
  Param(int value) : text_(std::to_string(value)) {}           // NOLINT
  Param(bool value) : text_(value ? "true" : "false") {}       // NOLINT
  Param(double value);                                         // NOLINT: shortest exact text
  Param(std::string_view text) : text_(std::string(text)) {}   // NOLINT
  Param(const std::string& text) : text_(text) {}              // NOLINT
  Param(const char* text) : text_(std::string(text)) {}        // NOLINT
  Param(std::nullopt_t) {}                                     // NOLINT
  template <typename T>
  Param(const std::optional<T>& value) {  // NOLINT
    if (value) text_ = Param(*value).text_;
  }
  const char* c_str() const { return text_ ? text_->c_str() : nullptr; }

 private:
  std::optional<std::string> text_;
};

/// A NOTIFY this connection received, after it ran LISTEN on the channel.
struct Notification {
  std::string channel;
  std::string payload;
};

class Connection {
 public:
  /// Connects to a URI ("postgresql://user@host:5432/db?connect_timeout=5") or key=value
  /// string; throws PgError (class 08) naming the reason when the server cannot be reached or
  /// refuses. The session's time zone is UTC.
  ///
  /// Unless the string sets them, a server that does not answer cannot hold a caller for
  /// long: connect_timeout 10 s; TCP keepalives after 10 s idle, every 5 s, 3 probes; and
  /// tcp_user_timeout 30 s for data sent and not acknowledged (a network that drops packets).
  /// Without these an API call behind a statement to a vanished server waits for the kernel's
  /// TCP retries, about 15 minutes.
  explicit Connection(const std::string& conninfo);
  ~Connection();
  Connection(Connection&& other) noexcept;
  Connection& operator=(Connection&& other) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// One statement with parameters; throws PgError unless it succeeded.
  Result exec(std::string_view sql, std::initializer_list<Param> params = {});
  /// One or more ';'-separated statements without parameters (DDL), in one implicit
  /// transaction unless they hold their own BEGIN/COMMIT.
  void execute(std::string_view sql);
  /// Inside BEGIN ... COMMIT (or a failed transaction awaiting ROLLBACK).
  bool in_transaction() const;
  /// A statement of the open transaction failed: only ROLLBACK is accepted now.
  bool transaction_failed() const;
  /// The connection is up, as far as libpq knows.
  bool is_open() const;
  /// The value in use of a connection option ("connect_timeout"), nullopt when unset.
  std::optional<std::string> option(std::string_view keyword) const;

  /// The socket to wait on for input (poll for POLLIN), -1 when there is no connection.
  int socket() const;
  /// Reads what the server sent (PQconsumeInput) and returns the notifications received so
  /// far, oldest first, without blocking; throws PgError (class 08) when the connection is
  /// lost. The next exec() reconnects; LISTEN must then be sent again.
  std::vector<Notification> take_notifications();

 private:
  friend class Transaction;

  /// Reconnects a connection libpq saw fail, unless a transaction was open on it.
  void reconnect_if_lost();
  /// The settings every session of ours has (UTC, warnings and up); at connect and reconnect.
  void set_session();
  [[noreturn]] void fail(pg_result* result, std::string_view sql);

  pg_conn* conn_ = nullptr;
  bool guarded_transaction_ = false;  // a Transaction is open: never reconnect under it
};

}  // namespace countershade::pg
