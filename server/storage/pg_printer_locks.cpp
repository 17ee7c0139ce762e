#include "server/storage/pg_printer_locks.h"

namespace countershade::pg {

std::int32_t printer_lock_key(std::string_view printer) {
  // FNV-1a, 32 bits, folded to 31 so the key stays a positive int4 (and a valid oid in
  // pg_locks.objid).
  std::uint32_t hash = 2166136261u;
  for (const char c : printer) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 16777619u;
  }
  return static_cast<std::int32_t>(hash & 0x7fffffffu);
}

PrinterLocks::PrinterLocks(const std::string& url)
    : owned_(std::in_place, url), connection_(&*owned_) {}

PrinterLocks::PrinterLocks(Connection& connection) : connection_(&connection) {}

bool PrinterLocks::try_lock(std::string_view printer) {
  // A session lock is counted: taken twice it needs two unlocks. Taking only what is not held
  // keeps one unlock enough.
  if (holds(printer)) return true;
  return connection_
             ->exec("SELECT pg_try_advisory_lock($1::int4, $2::int4)",
                    {kPrinterLockClass, printer_lock_key(printer)})
             .text(0, 0) == "t";
}

void PrinterLocks::unlock(std::string_view printer) {
  if (!holds(printer)) return;
  connection_->exec("SELECT pg_advisory_unlock($1::int4, $2::int4)",
                    {kPrinterLockClass, printer_lock_key(printer)});
}

bool PrinterLocks::holds(std::string_view printer) {
  return connection_
             ->exec(
                 "SELECT 1 FROM pg_locks WHERE locktype = 'advisory' AND granted"
                 " AND pid = pg_backend_pid() AND classid = $1::int4::oid"
                 " AND objid = $2::int4::oid AND objsubid = 2",
                 {kPrinterLockClass, printer_lock_key(printer)})
             .rows() == 1;
}

}  // namespace countershade::pg
