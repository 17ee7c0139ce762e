// OFF (Geomview): an optional [ST][C][N][4]OFF keyword, counts, then one vertex and one face per
// line. '#' starts a comment anywhere. COFF carries per-vertex colours as three or four values,
// integers 0-255 or reals 0-1; per-face colours after the indices are ignored.
#include "engine/io/detail/off_reader.h"

#include <cmath>
#include <limits>
#include <string>

#include "engine/io/detail/parse_input.h"
#include "engine/io/detail/text_scanner.h"

namespace countershade::detail {
namespace {

struct OffLayout {
  bool colors = false;
  bool normals = false;
  bool texcoords = false;
  bool homogeneous = false;  // 4OFF: x y z w
};

struct OffHeader {
  OffLayout layout;
  std::uint64_t vertex_count = 0;
  std::uint64_t face_count = 0;
  std::uint64_t line = 1;  // of the counts
};

/// The next line with content, comments removed; false at the end.
bool next_content_line(TextScanner& scan, std::string_view& line) {
  while (scan.next_line(line)) {
    line = line.substr(0, line.find('#'));
    Tokens tokens(line);
    if (!tokens.done()) return true;
  }
  return false;
}

/// The layout an [ST][C][N][4]OFF keyword names; the flags are accepted in any order.
std::optional<OffLayout> parse_keyword(std::string_view word) {
  if (!word.ends_with("OFF")) return std::nullopt;
  word.remove_suffix(3);
  OffLayout layout;
  while (!word.empty()) {
    if (word.starts_with("ST")) {
      layout.texcoords = true;
      word.remove_prefix(2);
      continue;
    }
    bool* flag = word.front() == 'C'   ? &layout.colors
                 : word.front() == 'N' ? &layout.normals
                 : word.front() == '4' ? &layout.homogeneous
                                       : nullptr;
    if (!flag || *flag) return std::nullopt;
    *flag = true;
    word.remove_prefix(1);
  }
  return layout;
}

OffHeader parse_header(TextScanner& scan, std::uint64_t file_size) {
  OffHeader header;
  std::string_view line;
  if (!next_content_line(scan, line)) scan.fail("no OFF header (only comments or blank lines)");
  Tokens tokens(line);
  std::string_view word;
  tokens.next(word);
  if (word.ends_with("OFF")) {
    const auto layout = parse_keyword(word);
    if (!layout) scan.fail("unsupported OFF variant " + quoted(word));
    header.layout = *layout;
    std::string_view next;
    Tokens after = tokens;
    if (after.next(next) && next == "BINARY") scan.fail("binary OFF is not supported");
    // The counts may follow the keyword on the same line.
    if (tokens.done()) {
      if (!next_content_line(scan, line)) scan.fail("file ends before the OFF counts");
      tokens = Tokens(line);
    }
  } else {
    tokens = Tokens(line);
  }
  std::string_view vertices, faces;
  if (!tokens.next(vertices) || !tokens.next(faces)) {
    scan.fail("expected vertex, face and edge counts");
  }
  if (!parse_integer(vertices, header.vertex_count) || !parse_integer(faces, header.face_count)) {
    scan.fail("counts " + quoted(vertices) + " " + quoted(faces) +
              " are not non-negative integers");
  }
  header.line = scan.line();
  // Each vertex takes at least "0 0 0\n" and each face at least "0\n".
  const std::uint64_t left = file_size - scan.offset() + 1;
  if (header.vertex_count > left / 6 || header.face_count > (left - header.vertex_count * 6) / 2) {
    scan.fail("header declares " + std::to_string(header.vertex_count) + " vertices and " +
              std::to_string(header.face_count) + " faces, more than the remaining " +
              std::to_string(file_size - scan.offset()) +
              " bytes can hold (truncated file or corrupt header)");
  }
  if (header.vertex_count > std::numeric_limits<std::uint32_t>::max()) {
    scan.fail("too many vertices to index");
  }
  return header;
}

float real_value(const TextScanner& scan, std::string_view token, const char* what) {
  double value;
  if (!parse_real(token, value)) scan.fail("expected a number, found " + quoted(token));
  if (!std::isfinite(value) || std::abs(value) > std::numeric_limits<float>::max()) {
    scan.fail(std::string(what) + " " + quoted(token) + " is not a finite float");
  }
  return static_cast<float>(value);
}

/// COFF colour channels: all integers are 0-255, otherwise reals 0-1 (Geomview's rule,
/// applied per vertex so that "1 0.5 0" reads as reals).
Color3f colour(const TextScanner& scan, const std::string_view* channels) {
  int bytes[3];
  bool integers = true;
  for (int c = 0; c < 3; ++c) integers = integers && parse_integer(channels[c], bytes[c]);
  float rgb[3];
  for (int c = 0; c < 3; ++c) {
    rgb[c] =
        integers ? static_cast<float>(bytes[c]) / 255.0f : real_value(scan, channels[c], "colour");
    rgb[c] = std::clamp(rgb[c], 0.0f, 1.0f);
  }
  return {rgb[0], rgb[1], rgb[2]};
}

class OffParser {
 public:
  explicit OffParser(const ParseInput& input) : input_(input), scan_(input.text(), input.name) {}

  ReadResult parse() {
    const OffHeader header = parse_header(scan_, input_.file_size);
    ReadProgress progress(input_.control, input_.bytes.size());
    TriangleMesh& mesh = result_.mesh;
    mesh.positions.reserve(static_cast<std::size_t>(header.vertex_count));
    if (header.layout.colors) mesh.colors.reserve(static_cast<std::size_t>(header.vertex_count));
    for (std::uint64_t i = 0; i < header.vertex_count; ++i) {
      vertex(header.layout, i);
      progress.at(scan_.offset());
    }
    mesh.triangles.reserve(
        bounded_count(header.face_count, input_.bytes.size() - scan_.offset(), 8));
    for (std::uint64_t i = 0; i < header.face_count; ++i) {
      face(header.vertex_count, i);
      progress.at(scan_.offset());
    }
    if (mesh.triangles.empty()) {
      fail_at_line(input_.name, header.line, "no faces with three or more corners");
    }
    result_.stats.had_colors = mesh.has_colors();
    progress.finish();
    return std::move(result_);
  }

 private:
  std::string_view content_line(const char* what, std::uint64_t index) {
    std::string_view line;
    if (!next_content_line(scan_, line)) {
      scan_.fail("file ends before " + std::string(what) + " " + std::to_string(index) +
                 " (truncated)");
    }
    return line;
  }

  void vertex(const OffLayout& layout, std::uint64_t index) {
    Tokens tokens(content_line("vertex", index));
    std::string_view values[16];
    std::size_t count = 0;
    while (count < std::size(values) && tokens.next(values[count])) ++count;
    const std::size_t coordinates = layout.homogeneous ? 4 : 3;
    const std::size_t fixed = coordinates + (layout.normals ? 3 : 0) + (layout.texcoords ? 2 : 0);
    if (count < fixed + (layout.colors ? 3 : 0)) {
      scan_.fail("vertex " + std::to_string(index) + " has " + std::to_string(count) +
                 " values, too few for this OFF variant");
    }
    result_.mesh.positions.emplace_back(real_value(scan_, values[0], "coordinate"),
                                        real_value(scan_, values[1], "coordinate"),
                                        real_value(scan_, values[2], "coordinate"));
    if (layout.colors) {
      // Colour sits after position and normal, before texture coordinates.
      const std::size_t first = coordinates + (layout.normals ? 3 : 0);
      result_.mesh.colors.push_back(colour(scan_, values + first));
    }
  }

  void face(std::uint64_t vertex_count, std::uint64_t index) {
    Tokens tokens(content_line("face", index));
    std::string_view token;
    std::uint64_t corners = 0;
    if (!tokens.next(token) || !parse_integer(token, corners)) {
      scan_.fail("face " + std::to_string(index) + " does not start with its corner count");
    }
    polygon_.clear();
    for (std::uint64_t k = 0; k < corners; ++k) {
      std::int64_t corner;
      if (!tokens.next(token)) {
        scan_.fail("face " + std::to_string(index) + " lists fewer than its " +
                   std::to_string(corners) + " corners");
      }
      if (!parse_integer(token, corner)) scan_.fail("bad vertex index " + quoted(token));
      if (corner < 0 || static_cast<std::uint64_t>(corner) >= vertex_count) {
        scan_.fail("face " + std::to_string(index) + ": vertex index " + std::to_string(corner) +
                   " is out of range (" + std::to_string(vertex_count) + " vertices)");
      }
      polygon_.push_back(static_cast<std::uint32_t>(corner));
    }
    const std::size_t added = append_fan(result_.mesh.triangles, polygon_);
    if (added == 0) ++result_.stats.faces_skipped;
    result_.stats.triangles_produced += added;
    ++result_.stats.polygons_read;
  }

  const ParseInput& input_;
  TextScanner scan_;
  ReadResult result_{{}, {MeshFormat::off}};
  std::vector<std::uint32_t> polygon_;
};

}  // namespace

bool is_off_keyword(std::string_view word) {
  return parse_keyword(word).has_value();
}

ReadResult read_off(const ParseInput& input) {
  return OffParser(input).parse();
}

MeshHeader probe_off(const ParseInput& input) {
  TextScanner scan(input.text(), input.name);
  const OffHeader header = parse_header(scan, input.file_size);
  return {MeshFormat::off, header.vertex_count, header.face_count, false};
}

}  // namespace countershade::detail
