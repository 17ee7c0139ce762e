#pragma once
// Internal to the mesh readers: a bounds-checked cursor over a binary file held in memory.
// Every read checks the remaining length first, so a truncated or lying file raises
// MeshFormatError with the byte offset instead of reading past the end.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "engine/base/errors.h"

namespace countershade::detail {

/// Reverses the bytes of an integer or float value.
template <typename T>
T byte_swapped(T value) {
  static_assert(std::is_trivially_copyable_v<T>);
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

/// Loads a T stored at p in the given byte order (p need not be aligned).
template <typename T>
T load(const std::byte* p, std::endian order) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return order == std::endian::native ? value : byte_swapped(value);
}

class BinaryCursor {
 public:
  BinaryCursor(std::span<const std::byte> bytes, std::string_view source_name,
               std::size_t offset = 0)
      : bytes_(bytes), source_name_(source_name), pos_(offset) {}

  std::size_t offset() const { return pos_; }
  std::size_t remaining() const { return bytes_.size() - pos_; }

  /// The next n bytes, consumed; throws when fewer remain. `what` names the data for the
  /// message ("vertex 12", "triangle count").
  const std::byte* take(std::size_t n, std::string_view what) {
    if (n > remaining()) {
      fail("file ends after " + std::to_string(bytes_.size()) + " bytes, inside " +
           std::string(what) + " (" + std::to_string(n) + " bytes needed, " +
           std::to_string(remaining()) + " left)");
    }
    const std::byte* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }

  /// The unread bytes' start, and advancing over n of them, for callers that checked
  /// remaining() for a whole record at once.
  const std::byte* here() const { return bytes_.data() + pos_; }
  void advance(std::size_t n) { pos_ += n; }

  template <typename T>
  T read(std::endian order, std::string_view what) {
    return load<T>(take(sizeof(T), what), order);
  }

  [[noreturn]] void fail(const std::string& message) const { fail_at(pos_, message); }
  [[noreturn]] void fail_at(std::size_t offset, const std::string& message) const {
    throw MeshFormatError({std::string(source_name_), std::nullopt, offset}, message);
  }

 private:
  std::span<const std::byte> bytes_;
  std::string_view source_name_;
  std::size_t pos_;
};

}  // namespace countershade::detail
