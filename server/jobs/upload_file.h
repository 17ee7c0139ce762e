#pragma once
// The file an upload streams into: created exclusively, written as bytes arrive, fsynced
// before the job is acknowledged. Removed by the destructor unless keep() was called.

#include <cstdint>
#include <filesystem>
#include <string_view>

namespace countershade::server {

class UploadFile {
 public:
  explicit UploadFile(std::filesystem::path path);
  ~UploadFile();
  UploadFile(const UploadFile&) = delete;
  UploadFile& operator=(const UploadFile&) = delete;

  /// Throws IoError with the OS error (e.g. "No space left on device").
  void write(std::string_view bytes);
  /// fsync and close; the file stays when keep() follows.
  void sync_and_close();
  void keep() { keep_ = true; }

  const std::filesystem::path& path() const { return path_; }
  std::uint64_t size() const { return size_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  bool keep_ = false;
};

/// fsync of a directory, so that a rename or a new file in it survives a crash.
void fsync_directory(const std::filesystem::path& dir);

}  // namespace countershade::server
