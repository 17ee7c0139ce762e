#pragma once
// A streaming multipart/form-data parser (RFC 7578): bytes go in as they arrive, in chunks of
// any size, and part data comes out through callbacks, so a 1 GB file part never sits in
// memory. Only a part's headers are buffered (bounded by header_limit_bytes).

#include <cstddef>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace countershade::server {

class MultipartError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PartHeaders {
  std::string name;                     // Content-Disposition's name
  std::optional<std::string> filename;  // Content-Disposition's filename, raw
  std::string content_type;             // "" when absent
};

struct MultipartCallbacks {
  std::function<void(const PartHeaders&)> on_part_begin;
  std::function<void(std::string_view data)> on_part_data;
  std::function<void()> on_part_end;
};

/// The value of a parameter in a header value such as
/// `form-data; name="file"; filename="a.ply"` (quoted or bare), if present.
std::optional<std::string> header_parameter(std::string_view value, std::string_view key);

/// The boundary parameter of a Content-Type "multipart/form-data; boundary=...", if any.
std::optional<std::string> multipart_boundary(std::string_view content_type);

class MultipartParser {
 public:
  MultipartParser(const std::string& boundary, MultipartCallbacks callbacks,
                  std::size_t header_limit_bytes = 16 * 1024, std::size_t max_parts = 16);

  /// Consumes a chunk; throws MultipartError on malformed input. Callbacks may throw too.
  void feed(std::string_view chunk);
  /// The body ended: throws unless the closing boundary was seen.
  void finish() const;
  bool done() const { return state_ == State::epilogue; }

 private:
  enum class State { preamble, after_boundary, headers, data, epilogue };
  /// One step of the state machine; false when it needs more bytes (or is done).
  bool step();
  bool skip_preamble();
  bool read_boundary_line();  // after a delimiter: "--" ends the body, else a part begins
  bool read_part_headers();
  bool read_part_data();
  void parse_headers(std::string_view block);

  std::string delimiter_;  // "\r\n--" + boundary
  MultipartCallbacks callbacks_;
  std::size_t header_limit_;
  std::size_t max_parts_;
  std::size_t parts_ = 0;
  State state_ = State::preamble;
  std::string buffer_;
};

}  // namespace countershade::server
