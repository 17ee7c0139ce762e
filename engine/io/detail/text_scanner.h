#pragma once
// Internal to the mesh readers: a line-counting cursor over a text file held in memory, and
// number parsing with std::from_chars. Errors raised through fail() name the file and the line
// of the text consumed last, so every text format reports faults the same way.

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "engine/base/errors.h"

namespace countershade::detail {

/// Throws MeshFormatError located at a line of a text file.
[[noreturn]] inline void fail_at_line(std::string_view source_name, std::uint64_t line,
                                      const std::string& message) {
  throw MeshFormatError({std::string(source_name), line, std::nullopt}, message);
}

inline bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

/// Splits one line into blank-separated tokens.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : rest_(line) {}

  bool next(std::string_view& token) {
    std::size_t i = 0;
    while (i < rest_.size() && is_blank(rest_[i])) ++i;
    if (i == rest_.size()) {
      rest_ = {};
      return false;
    }
    std::size_t j = i;
    while (j < rest_.size() && !is_blank(rest_[j])) ++j;
    token = rest_.substr(i, j - i);
    rest_.remove_prefix(j);
    return true;
  }
  /// Whether only blanks remain.
  bool done() {
    std::string_view ignored;
    Tokens copy = *this;
    return !copy.next(ignored);
  }

 private:
  std::string_view rest_;
};

/// Reads text line by line, or token by token across lines, counting lines (1-based).
class TextScanner {
 public:
  TextScanner(std::string_view text, std::string_view source_name)
      : text_(text), source_name_(source_name) {}

  bool at_end() const { return pos_ >= text_.size(); }
  std::size_t size() const { return text_.size(); }
  std::string_view source_name() const { return source_name_; }
  /// Byte offset of the first unread character.
  std::size_t offset() const { return pos_; }
  /// Number of the line the last returned line or token came from.
  std::uint64_t line() const { return line_; }

  /// The next line without its "\n" or "\r\n"; false at the end of the text.
  bool next_line(std::string_view& line) {
    if (at_end()) return false;
    const char* start = text_.data() + pos_;
    const void* newline = std::memchr(start, '\n', text_.size() - pos_);
    const std::size_t length =
        newline ? static_cast<std::size_t>(static_cast<const char*>(newline) - start)
                : text_.size() - pos_;
    line = std::string_view(start, length);
    pos_ += newline ? length + 1 : length;
    line_ = next_line_;
    ++next_line_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
  }

  /// The next blank-separated token, crossing line ends; false at the end of the text.
  bool next_token(std::string_view& token) {
    while (pos_ < text_.size() && (is_blank(text_[pos_]) || text_[pos_] == '\n')) {
      if (text_[pos_] == '\n') ++next_line_;
      ++pos_;
    }
    if (at_end()) return false;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_blank(text_[pos_]) && text_[pos_] != '\n') ++pos_;
    token = text_.substr(start, pos_ - start);
    line_ = next_line_;
    return true;
  }

  [[noreturn]] void fail(const std::string& message) const {
    fail_at_line(source_name_, line_ == 0 ? 1 : line_, message);
  }

 private:
  std::string_view text_;
  std::string_view source_name_;
  std::size_t pos_ = 0;
  std::uint64_t line_ = 0;
  std::uint64_t next_line_ = 1;
};

/// Parses a whole token as a real number ("+1.5", "-2e3", "nan" and "inf" included; callers
/// check finiteness where it matters). False when the token is not entirely a number or is out
/// of double range.
inline bool parse_real(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end && !token.empty();
}

/// Parses a whole token as an integer of type Int; false when it is not one or out of range.
template <typename Int>
bool parse_integer(std::string_view token, Int& value) {
  static_assert(std::is_integral_v<Int>);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end && !token.empty();
}

/// A token from the file, quoted for an error message: shortened, so that garbage cannot make
/// huge messages, and with every byte outside printable ASCII written as \xNN, so that the
/// message is valid UTF-8 whatever the file holds (the server sends it inside JSON, which
/// refuses invalid UTF-8; found by tests/fuzz).
inline std::string quoted(std::string_view token) {
  constexpr std::size_t kMax = 40;
  constexpr char kHex[] = "0123456789abcdef";
  std::string text = "'";
  for (char c : token.substr(0, kMax)) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte < 0x7f) {
      text += c;
    } else {
      text += "\\x";
      text += kHex[byte >> 4];
      text += kHex[byte & 0xf];
    }
  }
  if (token.size() > kMax) text += "...";
  return text + "'";
}

}  // namespace countershade::detail
