#include "server/http/multipart_parser.h"

#include <algorithm>
#include <cctype>

namespace countershade::server {
namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

}  // namespace

std::optional<std::string> header_parameter(std::string_view value, std::string_view key) {
  std::size_t pos = value.find(';');
  while (pos != std::string_view::npos) {
    std::string_view rest = trim(value.substr(pos + 1));
    const auto eq = rest.find('=');
    if (eq == std::string_view::npos) return std::nullopt;
    const std::string name = lower(trim(rest.substr(0, eq)));
    rest = trim(rest.substr(eq + 1));
    std::string parsed;
    std::size_t consumed = 0;
    if (!rest.empty() && rest.front() == '"') {
      std::size_t i = 1;
      for (; i < rest.size() && rest[i] != '"'; ++i) {
        // Only \" and \\ are escapes: browsers send a Windows path's backslashes as they are
        // (HTML's form encoding escapes only '"'), and the name sanitiser must see them.
        if (rest[i] == '\\' && i + 1 < rest.size() && (rest[i + 1] == '"' || rest[i + 1] == '\\')) {
          ++i;
        }
        parsed += rest[i];
      }
      consumed = std::min(i + 1, rest.size());
    } else {
      consumed = std::min(rest.find(';'), rest.size());
      parsed = std::string(trim(rest.substr(0, consumed)));
    }
    if (name == key) return parsed;
    const auto next = rest.find(';', consumed);
    if (next == std::string_view::npos) return std::nullopt;
    value = rest;
    pos = next;
  }
  return std::nullopt;
}

std::optional<std::string> multipart_boundary(std::string_view content_type) {
  const auto semicolon = content_type.find(';');
  if (lower(trim(content_type.substr(0, semicolon))) != "multipart/form-data") {
    return std::nullopt;
  }
  auto boundary = header_parameter(content_type, "boundary");
  // RFC 2046: 1 to 70 characters.
  if (!boundary || boundary->empty() || boundary->size() > 70) return std::nullopt;
  return boundary;
}

MultipartParser::MultipartParser(const std::string& boundary, MultipartCallbacks callbacks,
                                 std::size_t header_limit_bytes, std::size_t max_parts)
    : delimiter_("\r\n--" + boundary),
      callbacks_(std::move(callbacks)),
      header_limit_(header_limit_bytes),
      max_parts_(max_parts),
      // The first delimiter may open the body without a CRLF before it.
      buffer_("\r\n") {}

void MultipartParser::feed(std::string_view chunk) {
  if (state_ == State::epilogue) return;
  buffer_.append(chunk);
  while (step()) {
  }
}

void MultipartParser::finish() const {
  if (state_ != State::epilogue)
    throw MultipartError("multipart body ends before its closing boundary");
}

bool MultipartParser::step() {
  switch (state_) {
    case State::preamble:
      return skip_preamble();
    case State::after_boundary:
      return read_boundary_line();
    case State::headers:
      return read_part_headers();
    case State::data:
      return read_part_data();
    case State::epilogue:
      return false;
  }
  return false;
}

bool MultipartParser::skip_preamble() {
  const auto at = buffer_.find(delimiter_);
  if (at == std::string::npos) {
    // Keep only what could still be the start of the delimiter.
    if (buffer_.size() >= delimiter_.size()) {
      buffer_.erase(0, buffer_.size() - delimiter_.size() + 1);
    }
    return false;
  }
  buffer_.erase(0, at + delimiter_.size());
  state_ = State::after_boundary;
  return true;
}

bool MultipartParser::read_boundary_line() {
  if (buffer_.size() < 2) return false;
  if (buffer_.compare(0, 2, "--") == 0) {
    state_ = State::epilogue;
    buffer_.clear();
    return false;
  }
  // Transport padding (spaces, tabs) may precede the line break. Its limit is checked on the
  // padding itself, not on what has arrived so far, so that the verdict does not depend on how
  // the body is split into chunks (found by tests/fuzz/fuzz_multipart).
  constexpr std::size_t kMaxPadding = 256;
  std::size_t i = 0;
  while (i < buffer_.size() && (buffer_[i] == ' ' || buffer_[i] == '\t')) ++i;
  if (i > kMaxPadding) throw MultipartError("multipart: bad boundary line");
  if (i + 2 > buffer_.size()) return false;
  if (buffer_.compare(i, 2, "\r\n") != 0) throw MultipartError("multipart: bad boundary line");
  buffer_.erase(0, i + 2);
  if (++parts_ > max_parts_) throw MultipartError("multipart: too many parts");
  state_ = State::headers;
  return true;
}

bool MultipartParser::read_part_headers() {
  const auto end = buffer_.find("\r\n\r\n");
  const bool empty_headers = buffer_.compare(0, 2, "\r\n") == 0;
  if (end == std::string::npos && !empty_headers) {
    // Headers of header_limit_ bytes are allowed, so refuse only once their end could no longer
    // fall within it: the last 3 bytes may be the start of the blank line. (Checking the bytes
    // buffered alone made the verdict depend on the chunking; tests/fuzz.)
    if (buffer_.size() > header_limit_ + 3)
      throw MultipartError("multipart: part headers too large");
    return false;
  }
  if (empty_headers) {
    parse_headers({});
    buffer_.erase(0, 2);
  } else {
    if (end > header_limit_) throw MultipartError("multipart: part headers too large");
    parse_headers(std::string_view(buffer_).substr(0, end));
    buffer_.erase(0, end + 4);
  }
  state_ = State::data;
  return true;
}

bool MultipartParser::read_part_data() {
  const auto at = buffer_.find(delimiter_);
  if (at == std::string::npos) {
    // All but a possible partial delimiter at the end is part data.
    if (buffer_.size() >= delimiter_.size()) {
      const auto safe = buffer_.size() - delimiter_.size() + 1;
      callbacks_.on_part_data(std::string_view(buffer_).substr(0, safe));
      buffer_.erase(0, safe);
    }
    return false;
  }
  if (at > 0) callbacks_.on_part_data(std::string_view(buffer_).substr(0, at));
  callbacks_.on_part_end();
  buffer_.erase(0, at + delimiter_.size());
  state_ = State::after_boundary;
  return true;
}

void MultipartParser::parse_headers(std::string_view block) {
  PartHeaders headers;
  bool disposition = false;
  while (!block.empty()) {
    const auto eol = block.find("\r\n");
    const std::string_view line = block.substr(0, eol);
    block = eol == std::string_view::npos ? std::string_view{} : block.substr(eol + 2);
    const auto colon = line.find(':');
    if (colon == std::string_view::npos) throw MultipartError("multipart: malformed part header");
    const std::string name = lower(trim(line.substr(0, colon)));
    const std::string_view value = trim(line.substr(colon + 1));
    if (name == "content-disposition") {
      if (lower(value.substr(0, value.find(';'))) != "form-data") {
        throw MultipartError("multipart: part is not form-data");
      }
      headers.name = header_parameter(value, "name").value_or("");
      headers.filename = header_parameter(value, "filename");
      disposition = true;
    } else if (name == "content-type") {
      headers.content_type = std::string(value);
    }
  }
  if (!disposition || headers.name.empty()) {
    throw MultipartError("multipart: part without a Content-Disposition name");
  }
  callbacks_.on_part_begin(headers);
}

}  // namespace countershade::server
