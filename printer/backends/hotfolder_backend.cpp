#include "printer/backends/hotfolder_backend.h"

#include <fcntl.h>
#include <unistd.h>

#include <condition_variable>
#include <fstream>
#include <mutex>
#include <system_error>
#include <vector>

#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"

namespace countershade::printer {
namespace fs = std::filesystem;
namespace {

std::string os_message(const std::error_code& ec) {
  return ec.message();
}

// Sleeps for the poll interval, waking early when a stop is requested.
void pause(std::chrono::milliseconds interval, const std::stop_token& stop) {
  std::mutex mutex;
  std::condition_variable_any cv;
  std::unique_lock lock(mutex);
  cv.wait_for(lock, stop, interval, [] { return false; });
}

bool present(const fs::path& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

// Hidden leftovers of an attempt that died before its rename (AtomicFile's temporaries are
// dot-files in the same folder that carry the target's name).
void remove_stale_temporaries(const fs::path& folder, const std::string& base) {
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(folder, ec)) {
    const std::string name = item.path().filename().string();
    if (name.size() > 1 && name[0] == '.' && name.find(base) != std::string::npos) {
      fs::remove(item.path(), ec);
    }
  }
}

// Is an AtomicFile temporary of this file name (".NAME.tmp-...") in the folder?
bool has_temporary(const fs::path& folder, const std::string& name) {
  const std::string prefix = "." + name + ".tmp";
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(folder, ec)) {
    if (item.path().filename().string().starts_with(prefix)) return true;
  }
  return false;
}

void sync_directory(const fs::path& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0)
    throw IoError("cannot open " + folder.string() + ": " +
                  std::error_code(errno, std::generic_category()).message());
  const int result = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (result != 0)
    throw IoError("cannot sync " + folder.string() + ": " +
                  std::error_code(error, std::generic_category()).message());
}

}  // namespace

HotFolderBackend::HotFolderBackend(HotFolderUri uri, HotFolderOptions options)
    : uri_(std::move(uri)), options_(std::move(options)) {}

std::string HotFolderBackend::base_name(const std::string& job_id, std::int64_t entry_id) {
  std::string name;
  for (char c : job_id.substr(0, 96)) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '_' || c == '-';
    name.push_back(safe ? c : '_');
  }
  if (name.empty()) name = "job";
  return name + "." + std::to_string(entry_id);
}

SendOutcome HotFolderBackend::send(const SendRequest& request, std::stop_token stop) {
  const fs::path& folder = uri_.folder;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    return SendOutcome::retry("hot folder " + folder.string() + " is not there", true);
  }
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    return SendOutcome::failed("hot folder " + folder.string() + ": " +
                               os_message(std::error_code(errno, std::generic_category())));
  }
  const std::string base = base_name(request.job_id, request.entry_id);
  std::string extension = request.print_file.extension().string();
  if (extension.empty()) extension = ".wrl";
  const fs::path print_path = folder / (base + extension);
  const fs::path ticket_path = folder / (base + ".json");
  const fs::path failed_path = folder / (base + extension + ".failed");
  const fs::path processed_path = folder / "processed" / (base + extension);

  // A resend must neither print twice nor lose the print: what the consumer did with an earlier
  // attempt's file (taken, rejected) decides the outcome; a file still waiting is waited for
  // again; an attempt that died mid-hand-over left its hidden temporary unless the rename
  // happened, in which case the consumer has taken the file.
  if (request.attempt > 1) {
    if (present(processed_path))
      return SendOutcome::ok("taken by the consumer on an earlier attempt");
    if (present(failed_path))
      return SendOutcome::failed("rejected by the consumer: " + failed_path.string());
    if (request.handover_started) {
      if (present(print_path)) {
        if (uri_.pickup_timeout.count() == 0) return SendOutcome::ok("in the hot folder");
        return await_pickup(print_path, ticket_path, stop);
      }
      if (!has_temporary(folder, print_path.filename().string())) {
        return SendOutcome::ok("taken by the consumer on an earlier attempt");
      }
    }
  }
  remove_stale_temporaries(folder, base);

  SendOutcome written = write_files(request, print_path, ticket_path, stop);
  if (written.status != SendStatus::ok) return written;
  if (uri_.pickup_timeout.count() == 0) return SendOutcome::ok();
  return await_pickup(print_path, ticket_path, stop);
}

SendOutcome HotFolderBackend::write_files(const SendRequest& request, const fs::path& print_path,
                                          const fs::path& ticket_path,
                                          const std::stop_token& stop) {
  std::ifstream in(request.print_file, std::ios::binary);
  if (!in) return SendOutcome::failed("cannot read print file " + request.print_file.string());
  bool ticket_placed = false;
  try {
    AtomicFile ticket(ticket_path);
    ticket.write(request.ticket.dump(2) + "\n");
    AtomicFile print(print_path);
    std::vector<char> buffer(options_.copy_chunk_bytes);
    while (in) {
      if (stop.stop_requested()) return SendOutcome::canceled("canceled while writing");
      in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      const auto got = static_cast<std::size_t>(in.gcount());
      if (got > 0) print.write(std::span(reinterpret_cast<const std::byte*>(buffer.data()), got));
    }
    if (in.bad())
      return SendOutcome::failed("error reading print file " + request.print_file.string());
    // The temporaries' names must be on disk before the spool records the hand-over, or a
    // power cut could leave the mark without the evidence that the rename never happened.
    sync_directory(uri_.folder);
    if (request.on_handover) request.on_handover();
    if (options_.before_rename) options_.before_rename(print.temporary());
    ticket.commit();
    ticket_placed = true;
    print.commit();
  } catch (const Error& e) {
    std::error_code ec;
    if (ticket_placed) fs::remove(ticket_path, ec);
    if (!fs::is_directory(uri_.folder, ec)) {
      return SendOutcome::retry("hot folder " + uri_.folder.string() + " went away: " + e.what(),
                                true);
    }
    return SendOutcome::failed(e.what());
  }
  return SendOutcome::ok();
}

SendOutcome HotFolderBackend::await_pickup(const fs::path& print_path, const fs::path& ticket_path,
                                           const std::stop_token& stop) {
  const fs::path failed_path = print_path.string() + ".failed";
  const fs::path processed_path = print_path.parent_path() / "processed" / print_path.filename();
  const auto deadline = std::chrono::steady_clock::now() + uri_.pickup_timeout;
  // Withdraws the file; false when it was gone already, i.e. the consumer has it.
  const auto withdraw = [&] {
    std::error_code ec;
    const bool removed = fs::remove(print_path, ec);
    if (removed) fs::remove(ticket_path, ec);
    return removed;
  };
  const auto folder_gone = [&] {
    std::error_code ec;
    return !fs::is_directory(print_path.parent_path(), ec);
  };
  const auto went_away = [&] {
    return SendOutcome::retry(
        "hot folder " + print_path.parent_path().string() + " went away before pickup", true);
  };
  for (;;) {
    if (present(failed_path))
      return SendOutcome::failed("rejected by the consumer: " + failed_path.string());
    if (present(processed_path)) return SendOutcome::ok("moved to processed/");
    // A folder that vanished (an unmounted share, a removed directory) took the file with it:
    // that is not the consumer taking it. Sending again once the folder is back may print a
    // copy the consumer had already taken just before; losing the print would be worse.
    if (folder_gone()) return went_away();
    if (!present(print_path)) {
      pause(options_.pickup_settle, stop);
      if (folder_gone()) return went_away();
      if (present(processed_path)) return SendOutcome::ok("moved to processed/");
      return SendOutcome::ok("taken by the consumer");
    }
    if (stop.stop_requested()) {
      if (withdraw()) return SendOutcome::canceled("withdrawn from the hot folder");
      continue;  // taken at the last moment: the loop reports what the consumer did with it
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      if (withdraw()) {
        return SendOutcome::retry(
            "not picked up within " + std::to_string(uri_.pickup_timeout.count()) + " s", true);
      }
      continue;
    }
    pause(options_.poll_interval, stop);
  }
}

}  // namespace countershade::printer
