#include "server/jobs/bundle_main.h"

#include <algorithm>
#include <array>
#include <cctype>

#include "server/jobs/service_error.h"

namespace countershade::server {
namespace {

constexpr std::array<std::string_view, 8> kMeshExtensions = {".obj", ".gltf", ".glb", ".ply",
                                                             ".stl", ".off",  ".drc", ".wrl"};
constexpr std::size_t kNamesShown = 10;

bool has_extension(std::string_view name, std::string_view extension) {
  if (name.size() < extension.size()) return false;
  const auto tail = name.substr(name.size() - extension.size());
  return std::equal(tail.begin(), tail.end(), extension.begin(), [](char a, char b) {
    return std::tolower(static_cast<unsigned char>(a)) == b;
  });
}

std::string_view base_name(std::string_view path) {
  const auto slash = path.rfind('/');
  return slash == std::string_view::npos ? path : path.substr(slash + 1);
}

/// "'a.obj', 'b.ply'", at most kNamesShown of them.
std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < kNamesShown; ++i) {
    out += (i == 0 ? "'" : ", '") + names[i] + "'";
  }
  if (names.size() > kNamesShown) {
    out += " and " + std::to_string(names.size() - kNamesShown) + " more";
  }
  return out;
}

}  // namespace

bool is_mesh_name(std::string_view name) {
  return std::any_of(kMeshExtensions.begin(), kMeshExtensions.end(),
                     [&](std::string_view extension) { return has_extension(name, extension); });
}

bool is_zip_name(std::string_view name) {
  return has_extension(name, ".zip");
}

std::string choose_main_file(const std::vector<std::string>& files,
                             const std::optional<std::string>& main, const std::string& what) {
  if (main) {
    std::vector<std::string> named;
    for (const auto& file : files) {
      if (file == *main) return file;
      if (base_name(file) == *main) named.push_back(file);
    }
    if (named.size() == 1) return named.front();
    throw ServiceError(ServiceErrorCode::bad_upload,
                       named.empty() ? "main names '" + *main + "', which " + what +
                                           " does not hold (it holds " + quoted_list(files) + ")"
                                     : "main names '" + *main + "', which is the name of " +
                                           quoted_list(named) + ": give the whole path",
                       "main", "unknown_main");
  }
  std::vector<std::string> meshes;
  for (const auto& file : files) {
    if (is_mesh_name(file)) meshes.push_back(file);
  }
  if (meshes.size() == 1) return meshes.front();
  if (meshes.empty()) {
    throw ServiceError(ServiceErrorCode::unusable_upload,
                       what + " holds no mesh (.obj .gltf .glb .ply .stl .off .drc .wrl), only " +
                           quoted_list(files),
                       "file", "no_mesh");
  }
  throw ServiceError(ServiceErrorCode::unusable_upload,
                     what + " holds several meshes, " + quoted_list(meshes) +
                         ": name the one to enhance in the main field",
                     "main", "several_meshes");
}

}  // namespace countershade::server
