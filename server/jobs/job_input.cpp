#include "server/jobs/job_input.h"

#include <fstream>

#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "server/jobs/upload_file.h"

namespace countershade::server {
namespace {

const std::filesystem::path kBundleDir = "input";
const std::filesystem::path kMainFile = "input.main";

}  // namespace

std::filesystem::path job_input_path(const std::filesystem::path& job_dir,
                                     const std::string& format) {
  std::ifstream main(job_dir / kMainFile);
  if (!main) return job_dir / ("input." + format);
  std::string relative;
  std::getline(main, relative);
  if (relative.empty()) throw IoError("empty " + (job_dir / kMainFile).string());
  return job_dir / kBundleDir / std::filesystem::path(relative);
}

bool is_job_input(const std::filesystem::path& job_dir, const std::filesystem::path& entry) {
  // input.<format>, input.main and input.unpacking all start so; no result does.
  const auto name = entry.lexically_relative(job_dir).string();
  return name == kBundleDir || name.starts_with("input.");
}

void store_bundle_input(const std::filesystem::path& folder, const std::string& main,
                        const std::filesystem::path& job_dir) {
  std::filesystem::create_directories(job_dir);
  std::filesystem::rename(folder, job_dir / kBundleDir);
  fsync_directory(job_dir / kBundleDir);
  // Atomic, and fsynced with its folder: a crash leaves either no job or one with its main.
  write_file_atomically(job_dir / kMainFile, main + "\n");
  fsync_directory(job_dir);
  fsync_directory(job_dir.parent_path());
}

std::filesystem::path bundle_staging_dir(const std::filesystem::path& job_dir) {
  return job_dir / "input.unpacking";
}

}  // namespace countershade::server
