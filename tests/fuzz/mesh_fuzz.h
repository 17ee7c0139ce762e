#pragma once
// The body of every mesh-reader fuzzer: read the bytes as one format, then check what a reader
// promises (engine/io/mesh_reader.h). A read either succeeds with a mesh the rest of the engine can
// trust, or throws MeshFormatError with a short, located, printable message; any other
// exception, a crash, a leak or a sanitizer report is a finding. probe_mesh, which the server
// uses to accept uploads, must agree with what read_mesh then reads.

#include <cmath>
#include <cstdint>
#include <exception>
#include <span>
#include <string>

#include "engine/base/errors.h"
#include "engine/io/mesh_reader.h"
#include "fuzz_check.h"

namespace countershade::fuzz {

inline void check_mesh(const ReadResult& result, MeshFormat format) {
  const TriangleMesh& mesh = result.mesh;
  check(result.stats.format == format, "stats name another format");
  check(!mesh.triangles.empty(), "a read that succeeds returned no triangles");
  check(mesh.vertex_count() <= UINT32_MAX, "more vertices than a uint32 index reaches");
  for (const Triangle& t : mesh.triangles) {
    for (std::uint32_t index : t) {
      check(index < mesh.vertex_count(), "face index out of range",
            std::to_string(index) + " of " + std::to_string(mesh.vertex_count()));
    }
  }
  for (const Vec3f& p : mesh.positions) {
    check(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z), "non-finite position");
  }
  check(mesh.colors.empty() || mesh.colors.size() == mesh.positions.size(),
        "colours neither absent nor one per vertex");
  for (const Color3f& c : mesh.colors) {
    for (float channel : {c.r, c.g, c.b}) {
      check(channel >= 0.0f && channel <= 1.0f, "colour channel outside [0, 1]");
    }
  }
  check(result.stats.had_colors == mesh.has_colors(), "stats.had_colors disagrees with the mesh");
  check(result.stats.triangles_produced == mesh.triangle_count(),
        "stats.triangles_produced disagrees with the mesh");
}

inline void check_mesh_error(const MeshFormatError& error, const std::string& name) {
  check(error.where().file == name, "error names another file", error.what());
  check(error.where().line.has_value() || error.where().offset.has_value(),
        "error gives neither a line nor a byte offset", error.what());
  check_message(error.what(), 600);
}

inline int fuzz_mesh_reader(const std::uint8_t* data, std::size_t size, MeshFormat format) {
  const std::string name = "fuzz." + std::string(format_name(format));
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  std::optional<ReadResult> read;
  try {
    read = read_mesh(bytes, format, name);
    check_mesh(*read, format);
  } catch (const MeshFormatError& e) {
    check_mesh_error(e, name);
  } catch (const std::exception& e) {
    finding("read_mesh threw something other than MeshFormatError", e.what());
  }

  try {
    const MeshHeader header = probe_mesh(bytes, name);
    check(size > 0, "probe accepted an empty file");
    if (read && header.format == format) {
      const ReadResult& r = *read;
      if (header.vertex_count) {
        check(
            *header.vertex_count == r.mesh.vertex_count(),
            "probe's vertex count differs from the mesh read",
            std::to_string(*header.vertex_count) + " vs " + std::to_string(r.mesh.vertex_count()));
      }
      if (header.face_count) {
        check(*header.face_count == r.stats.polygons_read,
              "probe's face count differs from the faces read",
              std::to_string(*header.face_count) + " vs " + std::to_string(r.stats.polygons_read));
      }
    }
  } catch (const MeshFormatError& e) {
    check_mesh_error(e, name);
  } catch (const std::exception& e) {
    finding("probe_mesh threw something other than MeshFormatError", e.what());
  }
  return 0;
}

}  // namespace countershade::fuzz
