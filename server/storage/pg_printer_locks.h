#pragma once
// Which node drives a printer, when several share one PostgreSQL store (issue 17): a
// session-level advisory lock per printer, keyed by the printer's name, held on this class's
// own connection. PostgreSQL releases a session's locks when the session ends, so when the
// holding node dies its printers are free for another node with no expiry to wait for: within
// milliseconds of a kill -9 (the kernel closes the socket), but for a machine that vanished
// only once the server's TCP keepalive (tcp_keepalives_idle) notices the session is dead.
//
// Keys: pg_try_advisory_lock(kPrinterLockClass, a 31-bit FNV-1a hash of the name). The
// two-key form never meets the store's own bigint locks (migrations); two names with one hash
// share a lock, which is safe (one node drives both).
//
// Limit: pg::Connection reconnects by itself after a lost connection, and the locks do not
// survive that; holds() asks the server, so a holder can see that it lost them.
//
// Not thread-safe: one owner.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "server/storage/pg_connection.h"

namespace countershade::pg {

inline constexpr std::int32_t kPrinterLockClass = 1729;

/// The lock's second key for a printer name (0 .. 2^31 - 1).
std::int32_t printer_lock_key(std::string_view printer);

class PrinterLocks {
 public:
  /// Opens the dedicated connection; throws PgError when the store cannot be reached.
  explicit PrinterLocks(const std::string& url);
  /// On a connection of the caller's, which must outlive this (the PostgreSQL spool's: its
  /// claims check the lock in the same session, pg_spool_store.h).
  explicit PrinterLocks(Connection& connection);

  /// Takes the printer's lock unless another session holds it; true when this one holds it
  /// now (taking it again when held already changes nothing).
  bool try_lock(std::string_view printer);
  /// Lets the printer go (a no-op when not held).
  void unlock(std::string_view printer);
  /// Whether this session holds the printer's lock, as the server says.
  bool holds(std::string_view printer);

 private:
  std::optional<Connection> owned_;
  Connection* connection_;
};

}  // namespace countershade::pg
