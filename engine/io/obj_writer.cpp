// Wavefront OBJ with per-vertex colour: `v x y z r g b`, the extension MeshLab, Blender and
// most slicers read (colours as floats in [0, 1] after the position), and 1-based triangles.

#include "engine/base/atomic_file.h"
#include "engine/io/detail/color_channels.h"
#include "engine/io/detail/mesh_writer_checks.h"
#include "engine/io/detail/text_output.h"
#include "engine/io/mesh_writer.h"

namespace countershade {

void write_obj(const std::filesystem::path& path, const TriangleMesh& mesh,
               std::span<const Color3f> colors) {
  detail::check_writable(mesh, colors, true, "write_obj");
  AtomicFile file(path);
  detail::TextOutput out(file);
  out << "# Written by countershade: coordinates in millimetres, one colour per vertex "
         "(v x y z r g b).\n";
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Vec3f& p = mesh.positions[v];
    const Color3f& c = colors[v];
    out << "v " << p.x << " " << p.y << " " << p.z << " " << detail::unit_channel(c.r) << " "
        << detail::unit_channel(c.g) << " " << detail::unit_channel(c.b) << "\n";
  }
  for (const Triangle& t : mesh.triangles)
    out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  out.flush();
  file.commit();
}

}  // namespace countershade
