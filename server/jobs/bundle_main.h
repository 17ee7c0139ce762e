#pragma once
// Which file of a bundle (several files of one upload, or a ZIP's entries) is the mesh: the
// one the client's `main` field names, else the one file whose extension is a mesh format's.
// The others are what it refers to (an OBJ's MTL and images, a glTF's .bin and images).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace countershade::server {

/// .obj .gltf .glb .ply .stl .off .drc .wrl, any case.
bool is_mesh_name(std::string_view name);
/// .zip, any case.
bool is_zip_name(std::string_view name);

/// `files` are paths inside the bundle ('/'-separated); `main` is a whole path or a base name
/// that only one file has. `what` names the bundle in messages ("the upload", "the ZIP").
/// Throws ServiceError: bad_upload unknown_main (main names none of the files, or several),
/// unusable_upload no_mesh or several_meshes (naming them, and the `main` field).
std::string choose_main_file(const std::vector<std::string>& files,
                             const std::optional<std::string>& main, const std::string& what);

}  // namespace countershade::server
