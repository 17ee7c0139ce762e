#include "server/jobs/api_node_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <utility>

#include "engine/base/errors.h"
#include "server/log.h"

namespace countershade::server {

ApiNodeLock::~ApiNodeLock() {
  if (fd_ >= 0) ::close(fd_);
}

void ApiNodeLock::take() {
  if (fd_ >= 0) return;
  std::filesystem::create_directories(data_dir_);
  const auto path = data_dir_ / "countershade.db.api-lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError("cannot open " + path.string());
  bool logged = false;
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (!std::exchange(logged, true)) {
      log_line("info", "another api node runs on data dir " + data_dir_.string() +
                           " (its builds): waiting for it");
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  fd_ = fd;
}

}  // namespace countershade::server
