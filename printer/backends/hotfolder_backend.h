#pragma once
// Hot-folder backend: the print file and a JSON job ticket are written under hidden temporary
// names in the watched folder, fsynced, then renamed into place (engine/base/atomic_file.h), ticket
// first, so a watcher never sees half a file or a print without its ticket. Names come from the
// job id and the spool entry id ("<job>.<entry>.wrl", "<job>.<entry>.json"): a resend of the
// same entry replaces its earlier file instead of adding a second print. Just before the rename
// the spool records the hand-over (SendRequest::on_handover); after a crash, a leftover hidden
// temporary means the rename never happened (send again), no file at all means the consumer
// took it (done).
//
// With a pickup timeout the backend then waits for the consumer: the file disappearing or
// appearing in processed/ is success; a rename to "<name>.failed" is a rejection (failed). On
// timeout or cancel the file is withdrawn again, so it is never printed behind our back while
// the spooler believes it was not. A missing folder is "offline" (retry), whether it is gone
// before the send, vanishes while the files are written or while they wait for pickup;
// permission denied, disk full and other OS errors fail with the OS's message and leave
// nothing behind.

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>

#include "printer/backends/backend.h"

namespace countershade::printer {

struct HotFolderOptions {
  std::chrono::milliseconds poll_interval{100};  // while waiting for pickup
  /// A print file that is gone is only called taken once the folder is still there this long
  /// after: a folder being removed (rm -r, an unmount) loses its files a moment before the
  /// folder itself, and that moment must not read as a pickup.
  std::chrono::milliseconds pickup_settle{1000};
  std::size_t copy_chunk_bytes = 1 << 20;
  /// Test seam: called once the print file is completely written to its temporary name and the
  /// hand-over is recorded, right before anything is renamed into place (crash tests kill the
  /// process here).
  std::function<void(const std::filesystem::path& temporary)> before_rename;
};

class HotFolderBackend : public Backend {
 public:
  explicit HotFolderBackend(HotFolderUri uri, HotFolderOptions options = {});
  SendOutcome send(const SendRequest& request, std::stop_token stop) override;

  /// "<job id>.<entry id>" with anything outside [A-Za-z0-9_-] in the job id replaced by '_'.
  static std::string base_name(const std::string& job_id, std::int64_t entry_id);

 private:
  SendOutcome write_files(const SendRequest& request, const std::filesystem::path& print_path,
                          const std::filesystem::path& ticket_path, const std::stop_token& stop);
  SendOutcome await_pickup(const std::filesystem::path& print_path,
                           const std::filesystem::path& ticket_path, const std::stop_token& stop);

  HotFolderUri uri_;
  HotFolderOptions options_;
};

}  // namespace countershade::printer
