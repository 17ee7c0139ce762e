// AtomicFile: write to `.NAME.tmp-XXXXXX` beside the target, then fsync, rename and fsync the
// directory, so that after a crash the target is either the old file or the complete new one.
// The temporary is created with O_EXCL and mode 0666, so the umask applies as for any new file.

#include "engine/base/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <random>
#include <stdexcept>

#include "engine/base/os_error.h"

namespace countershade {
namespace {

constexpr std::size_t kBufferBytes = std::size_t{1} << 20;
constexpr int kNameAttempts = 64;

std::filesystem::path directory_of(const std::filesystem::path& target) {
  const std::filesystem::path parent = target.parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

/// Six random name characters from the OS's entropy source (no shared generator state).
std::string random_suffix() {
  static constexpr char kAlphabet[] =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  std::random_device random;
  std::string suffix(6, 'x');
  for (char& c : suffix) c = kAlphabet[random() % (sizeof kAlphabet - 1)];
  return suffix;
}

void write_all(int fd, const std::byte* data, std::size_t size, const std::filesystem::path& path) {
  while (size > 0) {
    const ssize_t written = ::write(fd, data, size);
    if (written < 0 && errno == EINTR) continue;
    if (written < 0) throw detail::os_error("cannot write", path, errno);
    data += written;
    size -= static_cast<std::size_t>(written);
  }
}

void fsync_directory(const std::filesystem::path& directory) {
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw detail::os_error("cannot open directory", directory, errno);
  const int result = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (result != 0) throw detail::os_error("cannot sync directory", directory, error);
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  const std::filesystem::path directory = directory_of(target_);
  const std::string name = "." + target_.filename().string() + ".tmp-";
  for (int attempt = 0; attempt < kNameAttempts && fd_ < 0; ++attempt) {
    temporary_ = directory / (name + random_suffix());
    fd_ = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST) {
      throw detail::os_error("cannot create a temporary file for", target_, errno);
    }
  }
  if (fd_ < 0) throw detail::os_error("cannot create a temporary file for", target_, EEXIST);
  buffer_.reserve(kBufferBytes);
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) ::unlink(temporary_.c_str());
}

void AtomicFile::write(std::span<const std::byte> bytes) {
  if (committed_ || fd_ < 0) throw std::logic_error("AtomicFile::write after commit");
  if (buffer_.size() + bytes.size() > kBufferBytes) flush_buffer();
  if (bytes.size() >= kBufferBytes) {
    write_all(fd_, bytes.data(), bytes.size(), temporary_);
  } else {
    buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  }
}

void AtomicFile::write(std::string_view text) {
  write(std::as_bytes(std::span(text)));
}

void AtomicFile::flush_buffer() {
  write_all(fd_, buffer_.data(), buffer_.size(), temporary_);
  buffer_.clear();
}

void AtomicFile::commit() {
  if (committed_ || fd_ < 0) throw std::logic_error("AtomicFile::commit twice");
  flush_buffer();
  if (::fsync(fd_) != 0) throw detail::os_error("cannot sync", temporary_, errno);
  const int fd = fd_;
  fd_ = -1;
  // close() reports deferred write errors on some file systems (NFS).
  if (::close(fd) != 0) throw detail::os_error("cannot close", temporary_, errno);
  if (::rename(temporary_.c_str(), target_.c_str()) != 0) {
    throw detail::os_error("cannot rename the temporary file to", target_, errno);
  }
  committed_ = true;
  fsync_directory(directory_of(target_));
}

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  AtomicFile file(path);
  file.write(contents);
  file.commit();
}

std::size_t remove_stale_temporaries(const std::filesystem::path& directory) {
  constexpr std::string_view kMarker = ".tmp-";
  constexpr std::size_t kSuffixLength = 6;
  std::error_code error;
  std::size_t removed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error)) {
    const std::string name = entry.path().filename().string();
    const auto marker = name.rfind(kMarker);
    const bool ours = name.size() > 1 && name[0] == '.' && marker != std::string::npos &&
                      marker > 1 && name.size() == marker + kMarker.size() + kSuffixLength;
    if (ours && entry.is_regular_file(error) && std::filesystem::remove(entry.path(), error)) {
      ++removed;
    }
  }
  return removed;
}

}  // namespace countershade
