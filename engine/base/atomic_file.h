#pragma once
// An output file that appears under its final name only when complete: data goes to a hidden
// temporary name in the same directory, commit() flushes, fsyncs the file, renames it over the
// target and fsyncs the directory. Destroyed without commit(), the temporary is removed.

#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

namespace countershade {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Buffered write; throws IoError with the OS error (e.g. "No space left on device").
  void write(std::span<const std::byte> bytes);
  void write(std::string_view text);
  void commit();

  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& temporary() const { return temporary_; }

 private:
  void flush_buffer();

  std::filesystem::path target_;
  std::filesystem::path temporary_;
  int fd_ = -1;
  std::vector<std::byte> buffer_;
  bool committed_ = false;
};

/// Writes a whole small file atomically (reports, tickets).
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

/// Removes the temporaries (`.NAME.tmp-XXXXXX`) that AtomicFiles of a process killed mid-write
/// left in `directory`, and returns how many. Only for when no AtomicFile can be open there
/// (a server's start, before its workers run). A missing directory has none.
std::size_t remove_stale_temporaries(const std::filesystem::path& directory);

}  // namespace countershade
