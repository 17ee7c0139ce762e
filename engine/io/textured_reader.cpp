// Textured scans through assimp. The scene is read with its node transforms baked in and its
// polygons triangulated; the meshes (one per material) are then joined into one TriangleMesh
// whose vertices are welded where their positions are bit-identical, so that the occlusion and
// the blur see one connected surface across UV seams and material borders, while every
// triangle keeps its own corners' texture coordinates.
#include "engine/io/textured_reader.h"

#include <assimp/GltfMaterial.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <bit>
#include <cctype>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "engine/base/errors.h"
#include "engine/io/image_reader.h"

namespace countershade {
namespace {

namespace fs = std::filesystem;

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

/// The file's text (at most max_bytes); empty when it cannot be read.
std::string read_text(const fs::path& path, std::size_t max_bytes = SIZE_MAX) {
  std::error_code error;
  const std::uintmax_t size = fs::file_size(path, error);
  std::ifstream in(path, std::ios::binary);
  if (error || !in) return {};
  std::string text;
  text.resize(static_cast<std::size_t>(std::min<std::uintmax_t>(max_bytes, size)));
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  return text;
}

/// Lines of text that start (after blanks) with keyword, with the keyword's argument and the
/// 1-based line number.
struct KeywordLine {
  std::uint64_t line;
  std::string argument;
};

std::vector<KeywordLine> keyword_lines(const std::string& text, std::string_view keyword,
                                       std::size_t most = SIZE_MAX) {
  std::vector<KeywordLine> found;
  std::istringstream in(text);
  std::string line;
  for (std::uint64_t number = 1; found.size() < most && std::getline(in, line); ++number) {
    const std::size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line.compare(start, keyword.size(), keyword) != 0) continue;
    const std::size_t after = start + keyword.size();
    if (after < line.size() && line[after] != ' ' && line[after] != '\t') continue;
    std::string argument = after < line.size() ? line.substr(after) : std::string();
    const std::size_t first = argument.find_first_not_of(" \t");
    const std::size_t last = argument.find_last_not_of(" \t\r");
    argument = first == std::string::npos ? "" : argument.substr(first, last - first + 1);
    found.push_back({number, argument});
  }
  return found;
}

/// A reference as an exporter wrote it, as a path on this system: Windows separators become
/// '/', relative paths are taken from the referring file's folder.
fs::path resolve_reference(const fs::path& folder, std::string reference) {
  std::replace(reference.begin(), reference.end(), '\\', '/');
  const fs::path path(reference);
  return (path.is_absolute() ? path : folder / path).lexically_normal();
}

bool obj_names_a_texture(const fs::path& path) {
  const std::string text = read_text(path);
  if (keyword_lines(text, "vt", 1).empty()) return false;
  for (const KeywordLine& lib : keyword_lines(text, "mtllib")) {
    const std::string mtl = read_text(resolve_reference(path.parent_path(), lib.argument));
    if (!keyword_lines(mtl, "map_Kd", 1).empty()) return true;
  }
  return false;
}

/// The PLY header's lines, up to end_header (at most 64 KiB are looked at).
std::string ply_header(const fs::path& path) {
  const std::string head = read_text(path, std::size_t{64} << 10);
  if (!head.starts_with("ply")) return {};
  const std::size_t end = head.find("end_header");
  return end == std::string::npos ? std::string() : head.substr(0, end);
}

bool ply_names_a_texture(const fs::path& path) {
  const std::string header = ply_header(path);
  if (keyword_lines(header, "comment TextureFile").empty()) return false;
  for (const char* property : {" texture_u", " s\n", " s\r", " texcoord"})
    if (header.find(property) != std::string::npos) return true;
  return false;
}

/// Where a reference to an image was written, for errors: the first line of `file` that
/// contains the reference (the MTL's map_Kd line, the glTF's "uri" line).
MeshFormatError::Location referring_location(const fs::path& file, const std::string& reference) {
  MeshFormatError::Location where{file.filename().string(), std::nullopt, std::nullopt};
  const std::string text = read_text(file, std::size_t{64} << 20);
  const std::size_t at = reference.empty() ? std::string::npos : text.find(reference);
  if (at != std::string::npos)
    where.line = 1 + static_cast<std::uint64_t>(std::count(
                         text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  return where;
}

/// Resolves and decodes the images of a scene's materials, each file once.
class ImageLoader {
 public:
  ImageLoader(const aiScene& scene, const fs::path& main_file, std::string format)
      : scene_(scene), main_file_(main_file), format_(std::move(format)) {
    if (format_ == "obj") {
      // Images are named in the MTL files; errors point there.
      const std::string text = read_text(main_file);
      for (const KeywordLine& lib : keyword_lines(text, "mtllib")) {
        const fs::path mtl = resolve_reference(main_file.parent_path(), lib.argument);
        if (!fs::exists(mtl))
          throw TextureImageError({main_file.filename().string(), lib.line, std::nullopt},
                                  lib.argument, "mtllib", "the material library does not exist");
        mtl_files_.push_back(mtl);
      }
    }
  }

  /// The image index of a material's colour texture, loading it on first use.
  std::optional<std::size_t> image_of(const aiMaterial& material, const std::string& name,
                                      std::vector<TextureImage>& images) {
    aiString reference;
    const bool found =
        material.GetTexture(aiTextureType_BASE_COLOR, 0, &reference) == aiReturn_SUCCESS ||
        material.GetTexture(aiTextureType_DIFFUSE, 0, &reference) == aiReturn_SUCCESS;
    if (!found || reference.length == 0) return std::nullopt;
    const std::string key = reference.C_Str();
    if (const auto known = loaded_.find(key); known != loaded_.end()) return known->second;
    images.push_back(load(key, name));
    loaded_.emplace(key, images.size() - 1);
    return images.size() - 1;
  }

 private:
  std::string field_for(const std::string& material) const {
    if (format_ == "obj") return "map_Kd of material '" + material + "'";
    if (format_ == "ply") return "comment TextureFile";
    return "baseColorTexture of material '" + material + "'";
  }

  /// The file whose text names the image: an MTL that mentions it, else the main file.
  fs::path referring_file(const std::string& reference) const {
    for (const fs::path& mtl : mtl_files_)
      if (read_text(mtl).find(reference) != std::string::npos) return mtl;
    return main_file_;
  }

  TextureImage load(const std::string& reference, const std::string& material) {
    TextureImage image;
    const std::string field = field_for(material);
    if (const aiTexture* embedded = scene_.GetEmbeddedTexture(reference.c_str())) {
      image.file = "embedded image " + reference;
      image.pixels = decode_embedded(*embedded, field, image.file);
      return image;
    }
    const fs::path referrer = referring_file(reference);
    const fs::path file = resolve_reference(referrer.parent_path(), reference);
    image.file = reference;
    try {
      image.pixels = read_image(file);
    } catch (const IoError& e) {
      const std::string why =
          fs::exists(file) ? std::string(e.what()) : file.string() + " does not exist";
      throw TextureImageError(referring_location(referrer, reference), reference, field, why);
    }
    return image;
  }

  Image decode_embedded(const aiTexture& texture, const std::string& field,
                        const std::string& what) const {
    if (texture.mHeight == 0) {
      // Compressed: mWidth is the size in bytes of a PNG or JPEG.
      const auto* bytes = reinterpret_cast<const std::byte*>(texture.pcData);
      try {
        return decode_image(std::span(bytes, texture.mWidth), what);
      } catch (const IoError& e) {
        throw TextureImageError({main_file_.filename().string(), std::nullopt, std::nullopt}, what,
                                field, e.what());
      }
    }
    Image image(static_cast<int>(texture.mWidth), static_cast<int>(texture.mHeight));
    for (int y = 0; y < image.height(); ++y)
      for (int x = 0; x < image.width(); ++x) {
        const aiTexel& t =
            texture
                .pcData[static_cast<std::size_t>(y) * texture.mWidth + static_cast<std::size_t>(x)];
        image.at(x, y) = {t.r, t.g, t.b};
      }
    return image;
  }

  const aiScene& scene_;
  fs::path main_file_;
  std::string format_;
  std::vector<fs::path> mtl_files_;
  std::map<std::string, std::size_t> loaded_;
};

Color3f color_of(const aiMaterial& material, const char* key, unsigned type, unsigned index,
                 Color3f fallback) {
  aiColor4D color;
  if (material.Get(key, type, index, color) != aiReturn_SUCCESS) return fallback;
  return {color.r, color.g, color.b};
}

/// The materials, with glTF's baseColorFactor multiplying its image; an OBJ's Kd beside a
/// map_Kd is ignored (the usual reading of MTL: the map replaces the colour).
std::vector<TextureMaterial> read_materials(const aiScene& scene, ImageLoader& loader,
                                            const std::string& format,
                                            std::vector<TextureImage>& images) {
  std::vector<TextureMaterial> materials;
  for (unsigned m = 0; m < scene.mNumMaterials; ++m) {
    const aiMaterial& source = *scene.mMaterials[m];
    TextureMaterial material;
    aiString name;
    if (source.Get(AI_MATKEY_NAME, name) == aiReturn_SUCCESS) material.name = name.C_Str();
    material.image = loader.image_of(source, material.name, images);
    const bool gltf = format == "gltf" || format == "glb";
    if (gltf) {
      material.factor = color_of(source, AI_MATKEY_BASE_COLOR, {1, 1, 1});
    } else if (!material.image) {
      material.factor = color_of(source, AI_MATKEY_COLOR_DIFFUSE, {1, 1, 1});
    }
    materials.push_back(std::move(material));
  }
  return materials;
}

/// Key of a position for welding: its three floats' bits.
struct PositionKey {
  std::uint32_t x, y, z;
  bool operator==(const PositionKey&) const = default;
};
struct PositionHash {
  std::size_t operator()(const PositionKey& k) const {
    return (std::size_t{k.x} * 0x9E3779B97F4A7C15ull) ^ (std::size_t{k.y} * 0xC2B2AE3D27D4EB4Full) ^
           (std::size_t{k.z} * 0x165667B19E3779F9ull);
  }
};

/// Appends every triangle of the scene's meshes, welding vertices by position.
std::size_t join_meshes(const aiScene& scene, TexturedMesh& out, const RunControl& control) {
  std::unordered_map<PositionKey, std::uint32_t, PositionHash> welded;
  std::size_t polygons = 0;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    control.checkpoint();
    const aiMesh& mesh = *scene.mMeshes[m];
    std::vector<std::uint32_t> index_of(mesh.mNumVertices);
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      const Vec3f position(p.x, p.y, p.z);
      const PositionKey key{std::bit_cast<std::uint32_t>(position.x),
                            std::bit_cast<std::uint32_t>(position.y),
                            std::bit_cast<std::uint32_t>(position.z)};
      const auto [it, added] =
          welded.emplace(key, static_cast<std::uint32_t>(out.mesh.positions.size()));
      if (added) out.mesh.positions.push_back(position);
      index_of[v] = it->second;
    }
    const aiVector3D* uv = mesh.HasTextureCoords(0) ? mesh.mTextureCoords[0] : nullptr;
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      ++polygons;
      if (face.mNumIndices != 3) continue;  // points and lines: no surface
      Triangle triangle;
      std::array<TexCoord, 3> corners;
      for (int c = 0; c < 3; ++c) {
        const unsigned v = face.mIndices[c];
        triangle[static_cast<std::size_t>(c)] = index_of[v];
        if (uv) corners[static_cast<std::size_t>(c)] = {uv[v].x, uv[v].y};
      }
      out.mesh.triangles.push_back(triangle);
      out.corner_uv.push_back(corners);
      out.face_material.push_back(mesh.mMaterialIndex);
    }
  }
  return polygons;
}

std::string format_of(const fs::path& path) {
  const std::string ext = lower_extension(path);
  return ext.empty() ? std::string() : ext.substr(1);
}

/// A PLY's `comment TextureFile NAME`: assimp does not turn it into a material texture, so a
/// material naming it is added here for faces of the default material.
void apply_ply_texture_comment(const fs::path& path, TexturedRead& read) {
  const std::vector<KeywordLine> comments = keyword_lines(ply_header(path), "comment TextureFile");
  if (comments.empty() || read.textured.has_texture()) return;
  const KeywordLine& comment = comments.front();
  const fs::path file = resolve_reference(path.parent_path(), comment.argument);
  TextureImage image;
  image.file = comment.argument;
  try {
    image.pixels = read_image(file);
  } catch (const IoError& e) {
    const std::string why =
        fs::exists(file) ? std::string(e.what()) : file.string() + " does not exist";
    throw TextureImageError({path.filename().string(), comment.line, std::nullopt},
                            comment.argument, "comment TextureFile", why);
  }
  read.textured.images.push_back(std::move(image));
  for (TextureMaterial& material : read.textured.materials) {
    material.image = 0;
    material.factor = {1, 1, 1};
  }
}

}  // namespace

bool has_texture_references(const fs::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".gltf" || ext == ".glb") return true;
  if (ext == ".obj") return obj_names_a_texture(path);
  if (ext == ".ply") return ply_names_a_texture(path);
  return false;
}

TexturedRead read_textured_mesh(const fs::path& path, const RunControl& control) {
  const std::string name = path.filename().string();
  if (!fs::is_regular_file(path)) throw IoError("cannot open " + path.string() + ": no such file");
  Assimp::Importer importer;
  // Vertex colours, normals and animation are not needed; keeping them out lets
  // JoinIdenticalVertices merge corners that differ only there.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_COLORS |
                                                          aiComponent_ANIMATIONS |
                                                          aiComponent_CAMERAS | aiComponent_LIGHTS);
  const aiScene* scene = importer.ReadFile(
      path.string(), aiProcess_RemoveComponent | aiProcess_Triangulate |
                         aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices);
  if (scene == nullptr || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0)
    throw MeshFormatError({name, std::nullopt, std::nullopt},
                          std::string("assimp cannot read it: ") + importer.GetErrorString());
  control.checkpoint();
  TexturedRead read;
  read.format = format_of(path);
  ImageLoader loader(*scene, path, read.format);
  read.textured.materials = read_materials(*scene, loader, read.format, read.textured.images);
  read.polygons_read = join_meshes(*scene, read.textured, control);
  if (read.format == "ply") apply_ply_texture_comment(path, read);
  if (read.textured.mesh.triangles.empty())
    throw MeshFormatError({name, std::nullopt, std::nullopt}, "no triangles in the scene");
  return read;
}

}  // namespace countershade
