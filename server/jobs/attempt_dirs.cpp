#include "server/jobs/attempt_dirs.h"

#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "server/jobs/upload_file.h"

namespace countershade::server {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kAttemptPrefix = "attempt-";

}  // namespace

fs::path attempt_dir(const fs::path& owner_dir, std::int64_t attempt) {
  return owner_dir / (std::string(kAttemptPrefix) + std::to_string(attempt));
}

void remove_earlier_attempts(const fs::path& owner_dir, const fs::path& keep) {
  std::error_code ignored;
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(owner_dir, ignored)) {
    if (entry.path().filename().string().starts_with(kAttemptPrefix) && entry.path() != keep) {
      stale.push_back(entry.path());
    }
  }
  for (const auto& path : stale) fs::remove_all(path, ignored);
}

void promote_attempt(const fs::path& attempt_dir) {
  if (!fs::exists(attempt_dir)) return;
  const auto owner_dir = attempt_dir.parent_path();
  std::vector<fs::path> results;
  for (const auto& entry : fs::directory_iterator(attempt_dir)) results.push_back(entry.path());
  for (const auto& from : results) {
    const auto to = owner_dir / from.filename();
    if (fs::is_directory(to)) fs::remove_all(to);
    fs::rename(from, to);
  }
  fsync_directory(owner_dir);
  fs::remove(attempt_dir);
}

}  // namespace countershade::server
