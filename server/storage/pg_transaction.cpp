#include "server/storage/pg_transaction.h"

namespace countershade::pg {

Transaction::Transaction(Connection& connection) : connection_(connection) {
  connection_.execute("BEGIN");
  connection_.guarded_transaction_ = true;
}

Transaction::~Transaction() {
  if (!open_) return;
  connection_.guarded_transaction_ = false;
  // A destructor cannot throw; a lost connection has rolled back on the server already.
  try {
    if (connection_.is_open() && connection_.in_transaction()) connection_.execute("ROLLBACK");
  } catch (const PgError&) {
  }
}

void Transaction::commit() {
  if (!open_) throw PgError("25000", "transaction already finished", "COMMIT");
  open_ = false;
  connection_.guarded_transaction_ = false;
  // COMMIT of a failed transaction "succeeds" as a ROLLBACK: say so instead.
  if (connection_.transaction_failed()) {
    connection_.execute("ROLLBACK");
    throw PgError("25P02", "transaction failed earlier; rolled back, not committed", "COMMIT");
  }
  connection_.execute("COMMIT");
}

void Transaction::rollback() {
  if (!open_) return;
  open_ = false;
  connection_.guarded_transaction_ = false;
  if (connection_.in_transaction()) connection_.execute("ROLLBACK");
}

}  // namespace countershade::pg
