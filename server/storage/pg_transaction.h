#pragma once
// A PostgreSQL transaction, rolled back by the destructor unless commit() was called, like
// sqlite::Transaction. READ COMMITTED (PostgreSQL's default): each statement sees what was
// committed before it began, and rows locked with SELECT ... FOR UPDATE stay locked until
// the end, which is how a store serialises changes of one row across connections and nodes.

#include "server/storage/pg_connection.h"

namespace countershade::pg {

class Transaction {
 public:
  explicit Transaction(Connection& connection);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void commit();
  /// Explicit rollback; the destructor does it quietly otherwise.
  void rollback();

 private:
  Connection& connection_;
  bool open_ = true;
};

}  // namespace countershade::pg
