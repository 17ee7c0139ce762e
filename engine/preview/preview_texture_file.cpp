#include "engine/preview/preview_texture_file.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <utility>

#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "engine/io/png_reader.h"
#include "engine/io/png_writer.h"

namespace countershade {
namespace {

constexpr std::string_view kMagic = "countershade preview texture\n";
constexpr std::uint32_t kVersion = 1;
// Names are file names and material names: anything longer is not one of our files.
constexpr std::uint32_t kMaxName = 4096;

template <typename T>
T little_endian(T value) {
  if constexpr (std::endian::native == std::endian::big) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    std::reverse(bytes, bytes + sizeof(T));
    std::memcpy(&value, bytes, sizeof(T));
  }
  return value;
}

class Writer {
 public:
  template <typename T>
  void put(T value) {
    value = little_endian(value);
    const auto* p = reinterpret_cast<const std::byte*>(&value);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  void put_bytes(std::span<const std::byte> data) {
    bytes_.insert(bytes_.end(), data.begin(), data.end());
  }
  void put_name(const std::string& name) {
    put(static_cast<std::uint32_t>(name.size()));
    put_bytes(std::as_bytes(std::span(name.data(), name.size())));
  }
  void put_png(const Image& image) {
    const std::vector<std::byte> png = encode_png(image);
    put(static_cast<std::uint64_t>(png.size()));
    put_bytes(png);
  }
  std::span<const std::byte> bytes() const { return bytes_; }

 private:
  std::vector<std::byte> bytes_;
};

/// Bounds-checked reads over the file's bytes: a truncated or lying file is a MeshFormatError
/// with the offset, never a read past the end.
class Reader {
 public:
  Reader(std::span<const std::byte> bytes, std::string file)
      : bytes_(bytes), file_(std::move(file)) {}

  std::span<const std::byte> take(std::uint64_t n, const std::string& what) {
    if (n > bytes_.size() - at_)
      fail("the file ends inside " + what + " (" + std::to_string(n) + " bytes needed, " +
           std::to_string(bytes_.size() - at_) + " left)");
    const auto out = bytes_.subspan(at_, static_cast<std::size_t>(n));
    at_ += static_cast<std::size_t>(n);
    return out;
  }
  template <typename T>
  T get(const std::string& what) {
    T value;
    std::memcpy(&value, take(sizeof(T), what).data(), sizeof(T));
    return little_endian(value);
  }
  std::string get_name(const std::string& what) {
    const auto n = get<std::uint32_t>(what + " length");
    if (n > kMaxName) fail(what + " is " + std::to_string(n) + " bytes long");
    const auto chars = take(n, what);
    return {reinterpret_cast<const char*>(chars.data()), chars.size()};
  }
  Image get_png(const std::string& what) {
    const auto png = take(get<std::uint64_t>(what + " length"), what);
    try {
      return decode_png(png, file_ + ": " + what);
    } catch (const IoError& e) {
      fail(e.what());
    }
  }
  bool at_end() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& message) const {
    throw MeshFormatError({file_, std::nullopt, at_}, "not a preview texture file: " + message);
  }

 private:
  std::span<const std::byte> bytes_;
  std::string file_;
  std::size_t at_ = 0;
};

std::vector<std::byte> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open the file");
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(path.string() + ": cannot read the file");
  const auto* data = reinterpret_cast<const std::byte*>(chars.data());
  return {data, data + chars.size()};
}

}  // namespace

void write_preview_texture(const std::filesystem::path& path, const TexturedMesh& shaded,
                           std::span<const TextureImage> scan_images) {
  const std::size_t triangles = shaded.mesh.triangle_count();
  if (scan_images.size() != shaded.images.size() || shaded.corner_uv.size() != triangles ||
      shaded.face_material.size() != triangles)
    throw Error("write_preview_texture: " + std::to_string(scan_images.size()) +
                " scan images for " + std::to_string(shaded.images.size()) + ", " +
                std::to_string(shaded.corner_uv.size()) + " UV triangles for " +
                std::to_string(triangles));
  Writer w;
  w.put_bytes(std::as_bytes(std::span(kMagic.data(), kMagic.size())));
  w.put(kVersion);
  w.put(static_cast<std::uint64_t>(shaded.mesh.vertex_count()));
  w.put(static_cast<std::uint64_t>(triangles));
  w.put(static_cast<std::uint32_t>(shaded.materials.size()));
  for (const TextureMaterial& m : shaded.materials) {
    w.put(m.factor.r);
    w.put(m.factor.g);
    w.put(m.factor.b);
    w.put(m.image ? static_cast<std::int64_t>(*m.image) : std::int64_t{-1});
    w.put_name(m.name);
  }
  w.put(static_cast<std::uint32_t>(shaded.images.size()));
  for (std::size_t i = 0; i < shaded.images.size(); ++i) {
    w.put(static_cast<std::uint8_t>(shaded.images[i].encoding == ColorEncoding::srgb ? 0 : 1));
    w.put_name(shaded.images[i].file);
    w.put_png(scan_images[i].pixels);
    w.put_png(shaded.images[i].pixels);
  }
  for (const std::uint32_t m : shaded.face_material) w.put(m);
  for (const auto& corners : shaded.corner_uv)
    for (const TexCoord& uv : corners) {
      w.put(uv.u);
      w.put(uv.v);
    }
  AtomicFile out(path);
  out.write(w.bytes());
  out.commit();
}

PreviewTexture read_preview_texture(const std::filesystem::path& path, std::size_t vertices,
                                    std::size_t triangles) {
  const std::vector<std::byte> bytes = read_bytes(path);
  Reader r(bytes, path.string());
  const auto magic = r.take(std::min(kMagic.size(), bytes.size()), "the signature");
  if (magic.size() != kMagic.size() || std::memcmp(magic.data(), kMagic.data(), kMagic.size()) != 0)
    r.fail("no '" + std::string(kMagic.substr(0, kMagic.size() - 1)) + "' signature");
  if (const auto version = r.get<std::uint32_t>("the version"); version != kVersion)
    r.fail("version " + std::to_string(version) + ", this build reads " + std::to_string(kVersion));
  const auto file_vertices = r.get<std::uint64_t>("the vertex count");
  const auto file_triangles = r.get<std::uint64_t>("the triangle count");
  if (file_vertices != vertices || file_triangles != triangles)
    r.fail("made for a mesh of " + std::to_string(file_vertices) + " vertices and " +
           std::to_string(file_triangles) + " triangles, not of " + std::to_string(vertices) +
           " and " + std::to_string(triangles));
  PreviewTexture out;
  const auto materials = r.get<std::uint32_t>("the material count");
  for (std::uint32_t i = 0; i < materials; ++i) {
    const std::string what = "material " + std::to_string(i);
    TextureMaterial m;
    m.factor.r = r.get<float>(what);
    m.factor.g = r.get<float>(what);
    m.factor.b = r.get<float>(what);
    const auto image = r.get<std::int64_t>(what);
    if (image >= 0) m.image = static_cast<std::size_t>(image);
    m.name = r.get_name(what + "'s name");
    out.shaded.materials.push_back(std::move(m));
  }
  const auto images = r.get<std::uint32_t>("the image count");
  for (std::uint32_t i = 0; i < images; ++i) {
    const std::string what = "image " + std::to_string(i);
    const auto encoding = r.get<std::uint8_t>(what + "'s encoding");
    if (encoding > 1) r.fail(what + " has encoding " + std::to_string(encoding));
    TextureImage shaded;
    shaded.encoding = encoding == 0 ? ColorEncoding::srgb : ColorEncoding::linear;
    shaded.file = r.get_name(what + "'s file name");
    TextureImage scan = shaded;
    scan.pixels = r.get_png(what + " (the scan's)");
    shaded.pixels = r.get_png(what + " (counter-shaded)");
    if (scan.pixels.width() != shaded.pixels.width() ||
        scan.pixels.height() != shaded.pixels.height())
      r.fail(what + ": the scan's and the counter-shaded images differ in size");
    out.scan_images.push_back(std::move(scan));
    out.shaded.images.push_back(std::move(shaded));
  }
  for (const TextureMaterial& m : out.shaded.materials)
    if (m.image && *m.image >= images)
      r.fail("material '" + m.name + "' names image " + std::to_string(*m.image) + " of " +
             std::to_string(images));
  // Whole arrays at once: one bounds check each, then plain copies.
  out.shaded.face_material.resize(triangles);
  const auto face_bytes = r.take(triangles * sizeof(std::uint32_t), "the triangles' materials");
  for (std::size_t t = 0; t < triangles; ++t) {
    std::uint32_t m;
    std::memcpy(&m, face_bytes.data() + t * sizeof m, sizeof m);
    m = little_endian(m);
    if (m >= materials)
      r.fail("triangle " + std::to_string(t) + " has material " + std::to_string(m) + " of " +
             std::to_string(materials));
    out.shaded.face_material[t] = m;
  }
  out.shaded.corner_uv.resize(triangles);
  const auto uv_bytes = r.take(triangles * 6 * sizeof(float), "the texture coordinates");
  for (std::size_t t = 0; t < triangles; ++t)
    for (std::size_t c = 0; c < 3; ++c) {
      float uv[2];
      std::memcpy(uv, uv_bytes.data() + (6 * t + 2 * c) * sizeof(float), sizeof uv);
      out.shaded.corner_uv[t][c] = {little_endian(uv[0]), little_endian(uv[1])};
    }
  if (!r.at_end()) r.fail("bytes after the texture coordinates");
  return out;
}

}  // namespace countershade
