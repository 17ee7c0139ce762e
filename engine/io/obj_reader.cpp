// Wavefront OBJ: `v x y z [r g b]` and `f` with v, v/vt, v//vn or v/vt/vn corners, negative
// (relative) indices and polygons. Everything else (vt, vn, groups, materials, lines) is
// ignored. Positive indices may refer forward, so their range is checked once at the end.
#include "engine/io/detail/obj_reader.h"

#include <cmath>
#include <limits>
#include <string>

#include "engine/io/detail/parse_input.h"
#include "engine/io/detail/text_scanner.h"

namespace countershade::detail {
namespace {

float coordinate(const TextScanner& scan, std::string_view token) {
  double value;
  if (!parse_real(token, value)) scan.fail("expected a number, found " + quoted(token));
  if (!std::isfinite(value) || std::abs(value) > std::numeric_limits<float>::max()) {
    scan.fail("coordinate " + quoted(token) + " is not a finite float");
  }
  return static_cast<float>(value);
}

class ObjParser {
 public:
  explicit ObjParser(const ParseInput& input) : input_(input), scan_(input.text(), input.name) {}

  ReadResult parse() {
    ReadProgress progress(input_.control, input_.bytes.size());
    std::string_view line;
    while (scan_.next_line(line)) {
      Tokens tokens(line);
      std::string_view keyword;
      if (tokens.next(keyword)) {
        if (keyword == "v") {
          vertex(tokens);
        } else if (keyword == "f") {
          face(tokens);
        }
      }
      progress.at(scan_.offset());
    }
    finish();
    progress.finish();
    return std::move(result_);
  }

 private:
  void vertex(Tokens& tokens) {
    float values[6];
    int count = 0;
    std::string_view token;
    while (count < 6 && tokens.next(token)) values[count++] = coordinate(scan_, token);
    if (count < 3) scan_.fail("vertex needs three coordinates");
    result_.mesh.positions.emplace_back(values[0], values[1], values[2]);
    // Four values are x y z w; six are x y z r g b, the common vertex-colour extension.
    if (count == 6) {
      result_.mesh.colors.push_back({values[3], values[4], values[5]});
      max_channel_ = std::max({max_channel_, values[3], values[4], values[5]});
    }
  }

  void face(Tokens& tokens) {
    polygon_.clear();
    std::string_view token;
    const std::int64_t defined = static_cast<std::int64_t>(result_.mesh.positions.size());
    while (tokens.next(token)) {
      const std::string_view reference = token.substr(0, token.find('/'));
      std::int64_t index;
      if (!parse_integer(reference, index)) {
        scan_.fail("bad vertex reference " + quoted(token) + " in face");
      }
      if (index == 0) scan_.fail("vertex index 0 in face (OBJ indices start at 1)");
      if (index < 0) {
        // Relative to the vertices defined so far.
        if (-index > defined) {
          scan_.fail("relative vertex index " + std::to_string(index) +
                     " reaches before the first vertex (" + std::to_string(defined) +
                     " defined so far)");
        }
        index += defined;
      } else {
        index -= 1;
        if (index > max_index_) {
          max_index_ = index;
          max_index_line_ = scan_.line();
        }
      }
      if (index > std::numeric_limits<std::uint32_t>::max() - 1) {
        scan_.fail("vertex index " + quoted(reference) + " is out of range");
      }
      polygon_.push_back(static_cast<std::uint32_t>(index));
    }
    const std::size_t added = append_fan(result_.mesh.triangles, polygon_);
    if (added == 0) ++result_.stats.faces_skipped;
    result_.stats.triangles_produced += added;
    ++result_.stats.polygons_read;
  }

  void finish() {
    TriangleMesh& mesh = result_.mesh;
    if (mesh.positions.empty()) scan_.fail("no vertices ('v' lines): not an OBJ mesh");
    if (max_index_ >= static_cast<std::int64_t>(mesh.positions.size())) {
      fail_at_line(input_.name, max_index_line_,
                   "vertex index " + std::to_string(max_index_ + 1) + " is out of range (" +
                       std::to_string(mesh.positions.size()) + " vertices)");
    }
    if (mesh.triangles.empty()) scan_.fail("no faces ('f' lines with three or more corners)");
    // Colours count only when every vertex has them; 0-255 values are scaled to 0-1.
    if (mesh.colors.size() != mesh.positions.size()) {
      mesh.colors.clear();
    } else {
      const float scale = max_channel_ > 1.0f ? 1.0f / 255.0f : 1.0f;
      for (Color3f& c : mesh.colors) {
        c = {std::clamp(c.r * scale, 0.0f, 1.0f), std::clamp(c.g * scale, 0.0f, 1.0f),
             std::clamp(c.b * scale, 0.0f, 1.0f)};
      }
    }
    mesh.colors.shrink_to_fit();
    result_.stats.had_colors = mesh.has_colors();
  }

  const ParseInput& input_;
  TextScanner scan_;
  ReadResult result_{{}, {MeshFormat::obj}};
  std::vector<std::uint32_t> polygon_;
  std::int64_t max_index_ = -1;
  std::uint64_t max_index_line_ = 0;
  float max_channel_ = 0.0f;
};

}  // namespace

ReadResult read_obj(const ParseInput& input) {
  return ObjParser(input).parse();
}

}  // namespace countershade::detail
