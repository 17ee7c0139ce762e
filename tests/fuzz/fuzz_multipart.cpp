// libFuzzer target: the streaming multipart/form-data parser (server/http/multipart_parser.h).
// Input: 4 control bytes (boundary length, header limit, part limit, chunking seed), the
// boundary, then the body. The body is parsed twice, in one piece and in pseudo-random chunks
// (down to single bytes, as a slow client sends them): both must reach the same verdict and, on
// success, the same parts with the same bytes. Callbacks must come in order (begin, data...,
// end), only MultipartError may be thrown, and the part limit holds. The header-parameter
// helpers get the same bytes as a Content-Type value.

#include <cstdint>
#include <exception>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.h"
#include "server/http/multipart_parser.h"

namespace countershade::fuzz {
namespace {

using server::MultipartError;
using server::MultipartParser;
using server::PartHeaders;

struct Part {
  PartHeaders headers;
  std::string data;
  bool ended = false;
  bool operator==(const Part& o) const {
    return headers.name == o.headers.name && headers.filename == o.headers.filename &&
           headers.content_type == o.headers.content_type && data == o.data && ended == o.ended;
  }
};

struct Outcome {
  std::vector<Part> parts;
  std::optional<std::string> error;  // MultipartError's message
};

Outcome parse(std::string_view boundary, std::string_view body, std::size_t header_limit,
              std::size_t max_parts, std::optional<std::uint32_t> chunk_seed) {
  Outcome out;
  bool in_part = false;
  server::MultipartCallbacks callbacks;
  callbacks.on_part_begin = [&](const PartHeaders& headers) {
    check(!in_part, "part begins inside another part");
    check(!headers.name.empty(), "part begins without a name");
    out.parts.push_back({headers, {}, false});
    in_part = true;
  };
  callbacks.on_part_data = [&](std::string_view data) {
    check(in_part, "data outside a part");
    check(!data.empty(), "empty data callback");
    out.parts.back().data.append(data);
  };
  callbacks.on_part_end = [&] {
    check(in_part, "part ends that never began");
    out.parts.back().ended = true;
    in_part = false;
  };
  MultipartParser parser(std::string(boundary), callbacks, header_limit, max_parts);
  try {
    if (!chunk_seed) {
      parser.feed(body);
    } else {
      std::uint32_t state = *chunk_seed | 1;
      std::size_t at = 0;
      while (at < body.size()) {
        state ^= state << 13, state ^= state >> 17, state ^= state << 5;
        const std::size_t length = (state & 3) == 0 ? 1 : 1 + (state >> 8) % 97;
        parser.feed(body.substr(at, length));
        at += length;
      }
    }
    parser.finish();
    check(parser.done(), "finish() accepted a body the parser is not done with");
  } catch (const MultipartError& e) {
    check_message(e.what(), 200);
    out.error = e.what();
  } catch (const std::exception& e) {
    finding("multipart parser threw something other than MultipartError", e.what());
  }
  check(out.parts.size() <= max_parts, "more parts than the limit");
  return out;
}

std::string describe(const Outcome& o) {
  std::string text = o.error ? "error '" + *o.error + "'" : std::string("ok");
  for (const Part& p : o.parts) {
    text += "; part '" + p.headers.name + "' " + std::to_string(p.data.size()) + " bytes" +
            (p.ended ? "" : " (open)");
  }
  return text;
}

}  // namespace
}  // namespace countershade::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace countershade::fuzz;
  if (size < 4) return 0;
  const std::size_t boundary_length = 1 + data[0] % 70;
  const std::size_t header_limit = 16 + std::size_t{data[1]} * 64;
  const std::size_t max_parts = 1 + data[2] % 16;
  const std::uint32_t chunk_seed = data[3] * 2654435761u;
  if (size < 4 + boundary_length) return 0;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::string_view boundary = input.substr(4, boundary_length);
  const std::string_view body = input.substr(4 + boundary_length);

  const Outcome whole = parse(boundary, body, header_limit, max_parts, std::nullopt);
  const Outcome chunked = parse(boundary, body, header_limit, max_parts, chunk_seed);
  check(whole.error.has_value() == chunked.error.has_value(),
        "the verdict depends on how the body is split into chunks",
        "whole: " + describe(whole) + "\n  chunked: " + describe(chunked));
  if (!whole.error) {
    check(whole.parts == chunked.parts, "the parts depend on how the body is split into chunks",
          "whole: " + describe(whole) + "\n  chunked: " + describe(chunked));
    std::size_t data_bytes = 0;
    for (const Part& p : whole.parts) {
      check(p.ended, "a part never ended in a body the parser accepted");
      data_bytes += p.data.size();
    }
    check(data_bytes <= body.size(), "more part data than body bytes");
  }

  // The same bytes as a Content-Type header value.
  const std::string_view content_type = input.substr(4);
  if (const auto found = countershade::server::multipart_boundary(content_type)) {
    check(!found->empty() && found->size() <= 70, "multipart_boundary outside 1-70 characters");
  }
  (void)countershade::server::header_parameter(content_type, "filename");
  return 0;
}
