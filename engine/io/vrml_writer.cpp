// VRML 2.0 for ZPrint: one Shape per part, each an IndexedFaceSet with per-vertex colours (ZPrint
// rejects per-face colour), coordinates as given (the pipeline passes millimetres). Numbers are
// formatted with std::to_chars (shortest form that reads back exactly) into a large buffer
// that is handed to the AtomicFile in pieces.

#include <algorithm>
#include <charconv>
#include <string>

#include "engine/base/atomic_file.h"
#include "engine/io/detail/mesh_writer_checks.h"
#include "engine/io/mesh_writer.h"

namespace countershade {
namespace {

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

/// A colour channel as VRML wants it, in [0, 1] (NaN becomes 0).
float unit(float channel) {
  return channel >= 0.0f ? std::min(channel, 1.0f) : 0.0f;
}

// One Shape: an IndexedFaceSet with its own per-vertex colours.
void write_shape(TextOutput& out, const TriangleMesh& mesh, std::span<const Color3f> colors) {
  out << "Shape {\n"
         "  appearance Appearance { material Material { } }\n"
         "  geometry IndexedFaceSet {\n"
         "    solid TRUE\n"
         "    colorPerVertex TRUE\n"
         "    coord Coordinate {\n"
         "      point [\n";
  for (const Vec3f& p : mesh.positions) {
    out << "        " << p.x << " " << p.y << " " << p.z << ",\n";
  }
  out << "      ]\n"
         "    }\n"
         "    color Color {\n"
         "      color [\n";
  for (const Color3f& c : colors) {
    out << "        " << unit(c.r) << " " << unit(c.g) << " " << unit(c.b) << ",\n";
  }
  out << "      ]\n"
         "    }\n"
         "    coordIndex [\n";
  for (const Triangle& t : mesh.triangles) {
    out << "      " << t[0] << ", " << t[1] << ", " << t[2] << ", -1,\n";
  }
  out << "    ]\n"
         "  }\n"
         "}\n";
}

}  // namespace

void write_vrml(const std::filesystem::path& path, const TriangleMesh& mesh,
                std::span<const Color3f> colors) {
  const VrmlShape shape{.mesh = mesh, .colors = colors};
  write_vrml(path, std::span<const VrmlShape>(&shape, 1));
}

void write_vrml(const std::filesystem::path& path, std::span<const VrmlShape> shapes) {
  for (const VrmlShape& shape : shapes)
    detail::check_writable(shape.mesh, shape.colors, true, "write_vrml");
  AtomicFile file(path);
  TextOutput out(file);
  out << "#VRML V2.0 utf8\n"
         "# Written by countershade: coordinates in millimetres, one colour per vertex.\n";
  for (const VrmlShape& shape : shapes) write_shape(out, shape.mesh, shape.colors);
  out.flush();
  file.commit();
}

}  // namespace countershade
