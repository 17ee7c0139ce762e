#pragma once
// One api node per data dir on a shared store (issue 17): the printer spool is rows of the
// store, but builds (and auto-batching) are still the data dir's SQLite file, which two nodes
// must not run at once. A second api node waits here, as a standby, until the holder is gone:
// an exclusive flock on `countershade.db.api-lock` (on NFS the client turns it into a lock of
// the whole file, which the server drops when the holder's client dies or its lease runs out).
// The SQLite store needs none: its spooler takes the same kind of lock.

#include <filesystem>

namespace countershade::server {

class ApiNodeLock {
 public:
  explicit ApiNodeLock(std::filesystem::path data_dir) : data_dir_(std::move(data_dir)) {}
  ~ApiNodeLock();
  ApiNodeLock(const ApiNodeLock&) = delete;
  ApiNodeLock& operator=(const ApiNodeLock&) = delete;

  /// Takes the lock, waiting (and saying so once in the log) while another node holds it.
  /// Throws IoError when the file cannot be opened.
  void take();

 private:
  std::filesystem::path data_dir_;
  int fd_ = -1;
};

}  // namespace countershade::server
