#pragma once
// Internal to the text mesh writers (VRML, OBJ): text assembled in a large block and handed to
// an AtomicFile in pieces. Numbers are formatted with std::to_chars, the shortest form that
// reads back exactly.

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>

#include "engine/base/atomic_file.h"

namespace countershade::detail {

/// Text assembled in a fixed-size block and flushed to the file when nearly full.
class TextOutput {
 public:
  explicit TextOutput(AtomicFile& file) : file_(file) { text_.reserve(kBlockBytes + kSlack); }

  TextOutput& operator<<(std::string_view text) {
    text_ += text;
    flush_if_full();
    return *this;
  }
  TextOutput& operator<<(float value) { return number(value); }
  TextOutput& operator<<(std::uint32_t value) { return number(value); }

  void flush() {
    file_.write(text_);
    text_.clear();
  }

 private:
  static constexpr std::size_t kBlockBytes = std::size_t{1} << 20;
  static constexpr std::size_t kSlack = 64;

  template <typename T>
  TextOutput& number(T value) {
    char digits[32];
    const auto [end, ec] = std::to_chars(digits, digits + sizeof digits, value);
    text_.append(digits, static_cast<std::size_t>(end - digits));
    flush_if_full();
    return *this;
  }
  void flush_if_full() {
    if (text_.size() >= kBlockBytes) flush();
  }

  AtomicFile& file_;
  std::string text_;
};

}  // namespace countershade::detail
