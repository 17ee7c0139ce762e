// 3MF with lib3mf 1.8 (Debian 12's): a model in millimetres, a mesh object and a build item per
// part, corner colours through lib3mf's property handler, which writes them as the Materials
// and Properties extension's m:colorgroup with pid/p1/p2/p3 on each triangle; textures as
// texture2d resources whose PNGs are attachments of the package. lib3mf assembles the ZIP in
// memory; the bytes then go through an AtomicFile, so the file appears complete or not at all.

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/base/atomic_file.h"
#include "engine/io/detail/color_channels.h"
#include "engine/io/detail/lib3mf_handle.h"
#include "engine/io/detail/mesh_writer_checks.h"
#include "engine/io/mesh_writer.h"
#include "engine/io/png_writer.h"

namespace countershade {
namespace {

using detail::check;
using detail::Lib3mf;

// The relationship a texture's part has to the model part (3MF core specification, 3D Texture).
constexpr char kTextureRelationship[] =
    "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dtexture";

Lib3mf new_model() {
  Lib3mf model;
  check(NMR::lib3mf_createmodel(model.out()), nullptr, "write_3mf: lib3mf_createmodel");
  check(NMR::lib3mf_model_setunit(model.get(), NMR::MODELUNIT_MILLIMETER), model.get(),
        "write_3mf: lib3mf_model_setunit");
  return model;
}

NMR::MODELMESHCOLOR_SRGB srgb(const Color3f& c) {
  return {detail::channel_byte(c.r), detail::channel_byte(c.g), detail::channel_byte(c.b), 255};
}

/// A mesh object named `name` with the mesh's vertices and triangles (placed: no transform).
Lib3mf add_mesh_object(NMR::PLib3MFBase* model, const TriangleMesh& mesh, const std::string& name) {
  Lib3mf object;
  check(NMR::lib3mf_model_addmeshobject(model, object.out()), model,
        "write_3mf: lib3mf_model_addmeshobject");
  check(NMR::lib3mf_object_setnameutf8(object.get(), name.c_str()), object.get(),
        "write_3mf: lib3mf_object_setnameutf8");
  std::vector<NMR::MODELMESHVERTEX> vertices(mesh.vertex_count());
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    const Vec3f& p = mesh.positions[v];
    vertices[v] = {{p.x, p.y, p.z}};
  }
  std::vector<NMR::MODELMESHTRIANGLE> triangles(mesh.triangle_count());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Triangle& tri = mesh.triangles[t];
    triangles[t] = {{tri[0], tri[1], tri[2]}};
  }
  check(NMR::lib3mf_meshobject_setgeometry(object.get(), vertices.data(),
                                           static_cast<DWORD>(vertices.size()), triangles.data(),
                                           static_cast<DWORD>(triangles.size())),
        object.get(), "write_3mf: lib3mf_meshobject_setgeometry");
  return object;
}

/// Each triangle's three corners take their vertices' colours.
NMR::MODELMESH_TRIANGLECOLOR_SRGB corner_colors(const Triangle& t,
                                                std::span<const Color3f> colors) {
  return {{srgb(colors[t[0]]), srgb(colors[t[1]]), srgb(colors[t[2]])}};
}

Lib3mf property_handler(const Lib3mf& object) {
  Lib3mf handler;
  check(NMR::lib3mf_meshobject_createpropertyhandler(object.get(), handler.out()), object.get(),
        "write_3mf: lib3mf_meshobject_createpropertyhandler");
  return handler;
}

/// The object's default colour (its pid/pindex, which the extension wants on an object whose
/// triangles carry properties): the first vertex's, any colour of the part would do.
void set_default_color(const Lib3mf& object, const Color3f& color) {
  Lib3mf handler;
  check(NMR::lib3mf_object_createdefaultpropertyhandler(object.get(), handler.out()), object.get(),
        "write_3mf: lib3mf_object_createdefaultpropertyhandler");
  const NMR::MODELMESHCOLOR_SRGB c = srgb(color);
  check(NMR::lib3mf_defaultpropertyhandler_setcolorrgb(handler.get(), c.m_Red, c.m_Green, c.m_Blue),
        handler.get(), "write_3mf: lib3mf_defaultpropertyhandler_setcolorrgb");
}

void add_build_item(NMR::PLib3MFBase* model, const Lib3mf& object) {
  Lib3mf item;
  check(NMR::lib3mf_model_addbuilditem(model, object.get(), nullptr, item.out()), model,
        "write_3mf: lib3mf_model_addbuilditem");
}

/// One texture2d resource holding the image as PNG; returns its resource id.
DWORD add_texture(NMR::PLib3MFBase* model, const TextureImage& image, std::size_t index) {
  std::string part = "/3D/Textures/texture_" + std::to_string(index) + ".png";
  std::string relationship = kTextureRelationship;
  Lib3mf attachment;
  check(NMR::lib3mf_model_addattachmentutf8(model, part.data(), relationship.data(),
                                            attachment.out()),
        model, "write_textured_3mf: lib3mf_model_addattachmentutf8");
  std::vector<std::byte> png = encode_png(image.pixels);
  check(NMR::lib3mf_attachment_readfrombuffer(attachment.get(), reinterpret_cast<BYTE*>(png.data()),
                                              png.size()),
        attachment.get(), "write_textured_3mf: lib3mf_attachment_readfrombuffer");
  Lib3mf texture;
  check(NMR::lib3mf_model_addtexture2dfromattachment(model, attachment.get(), texture.out()), model,
        "write_textured_3mf: lib3mf_model_addtexture2dfromattachment");
  check(NMR::lib3mf_texture2d_setcontenttype(texture.get(), NMR::MODELTEXTURETYPE_PNG),
        texture.get(), "write_textured_3mf: lib3mf_texture2d_setcontenttype");
  check(NMR::lib3mf_texture2d_settilestyleuv(texture.get(), NMR::MODELTEXTURETILESTYLE_WRAP,
                                             NMR::MODELTEXTURETILESTYLE_WRAP),
        texture.get(), "write_textured_3mf: lib3mf_texture2d_settilestyleuv");
  DWORD id = 0;
  check(NMR::lib3mf_resource_getresourceid(texture.get(), &id), texture.get(),
        "write_textured_3mf: lib3mf_resource_getresourceid");
  return id;
}

/// The package as lib3mf writes it: at the position it last sought to (its ZIP writer goes
/// back to patch headers), growing as needed. The callbacks have the types of lib3mf's
/// Common/Platform/NMR_ExportStream_Callback.h (ExportStream_WriteCallbackType and
/// ExportStream_SeekCallbackType, not included: that header pulls in iostream and more) and
/// return 0 for success.
struct PackageBytes {
  std::vector<std::byte> bytes;
  std::size_t position = 0;

  static std::uint32_t write(std::uint8_t* data, std::uint32_t size, void* self) {
    auto& sink = *static_cast<PackageBytes*>(self);
    if (sink.position + size > sink.bytes.size()) sink.bytes.resize(sink.position + size);
    std::memcpy(sink.bytes.data() + sink.position, data, size);
    sink.position += size;
    return 0;
  }
  static std::uint32_t seek(std::uint64_t position, void* self) {
    auto& sink = *static_cast<PackageBytes*>(self);
    if (position > sink.bytes.size()) return 1;
    sink.position = static_cast<std::size_t>(position);
    return 0;
  }
};

/// The package's bytes, through an AtomicFile. lib3mf writes them once into memory with
/// callbacks (its writetobuffer would need getstreamsize first, which writes the whole package
/// a first time just to count: twice the time, measured 6.4 + 5.2 s for 2 M triangles).
void write_model(const std::filesystem::path& path, const Lib3mf& model) {
  Lib3mf writer;
  check(NMR::lib3mf_model_querywriter(model.get(), "3mf", writer.out()), model.get(),
        "write_3mf: lib3mf_model_querywriter");
  PackageBytes package;
  std::uint32_t (*write)(std::uint8_t*, std::uint32_t, void*) = &PackageBytes::write;
  std::uint32_t (*seek)(std::uint64_t, void*) = &PackageBytes::seek;
  check(NMR::lib3mf_writer_writetocallback(writer.get(), reinterpret_cast<void*>(write),
                                           reinterpret_cast<void*>(seek), &package),
        writer.get(), "write_3mf: lib3mf_writer_writetocallback");
  AtomicFile file(path);
  file.write(package.bytes);
  file.commit();
}

}  // namespace

void write_3mf(const std::filesystem::path& path, std::span<const MeshPart> parts) {
  for (const MeshPart& part : parts)
    detail::check_writable(part.mesh, part.colors, true, "write_3mf");
  const Lib3mf model = new_model();
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const MeshPart& part = parts[i];
    const Lib3mf object = add_mesh_object(model.get(), part.mesh, "part " + std::to_string(i + 1));
    if (part.mesh.triangle_count() > 0) {
      std::vector<NMR::MODELMESH_TRIANGLECOLOR_SRGB> corners;
      corners.reserve(part.mesh.triangle_count());
      for (const Triangle& t : part.mesh.triangles)
        corners.push_back(corner_colors(t, part.colors));
      const Lib3mf handler = property_handler(object);
      check(NMR::lib3mf_propertyhandler_setgradientcolorarray(handler.get(), corners.data()),
            handler.get(), "write_3mf: lib3mf_propertyhandler_setgradientcolorarray");
      set_default_color(object, part.colors[part.mesh.triangles[0][0]]);
    }
    add_build_item(model.get(), object);
  }
  write_model(path, model);
}

void write_3mf(const std::filesystem::path& path, const TriangleMesh& mesh,
               std::span<const Color3f> colors) {
  const MeshPart part{.mesh = mesh, .colors = colors};
  write_3mf(path, std::span<const MeshPart>(&part, 1));
}

void write_textured_3mf(const std::filesystem::path& path, const TexturedMesh& mesh,
                        std::span<const Color3f> colors) {
  detail::check_writable(mesh.mesh, colors, true, "write_textured_3mf");
  if (mesh.corner_uv.size() != mesh.mesh.triangle_count() ||
      mesh.face_material.size() != mesh.mesh.triangle_count())
    throw std::invalid_argument("write_textured_3mf: texture coordinates or materials missing");
  for (std::uint32_t material : mesh.face_material)
    if (material >= mesh.materials.size())
      throw std::invalid_argument("write_textured_3mf: a triangle names material " +
                                  std::to_string(material) + " of " +
                                  std::to_string(mesh.materials.size()));
  for (const TextureMaterial& material : mesh.materials)
    if (material.image && *material.image >= mesh.images.size())
      throw std::invalid_argument("write_textured_3mf: no image " +
                                  std::to_string(*material.image));
  const Lib3mf model = new_model();
  std::vector<DWORD> texture_ids;
  for (std::size_t i = 0; i < mesh.images.size(); ++i)
    texture_ids.push_back(add_texture(model.get(), mesh.images[i], i + 1));
  const Lib3mf object = add_mesh_object(model.get(), mesh.mesh, "part 1");
  // Per triangle: texture coordinates where its material has an image, corner colours where
  // it has none (lib3mf groups them into texture2dgroups and a colorgroup when writing).
  const Lib3mf handler = property_handler(object);
  for (std::size_t t = 0; t < mesh.mesh.triangle_count(); ++t) {
    const TextureMaterial& material = mesh.materials[mesh.face_material[t]];
    const auto index = static_cast<DWORD>(t);
    if (material.image) {
      NMR::MODELMESHTEXTURE2D uv{};
      uv.m_nTextureID = texture_ids[*material.image];
      for (std::size_t k = 0; k < 3; ++k) {
        uv.m_fU[k] = mesh.corner_uv[t][k].u;
        uv.m_fV[k] = mesh.corner_uv[t][k].v;
      }
      check(NMR::lib3mf_propertyhandler_settexture(handler.get(), index, &uv), handler.get(),
            "write_textured_3mf: lib3mf_propertyhandler_settexture");
    } else {
      NMR::MODELMESH_TRIANGLECOLOR_SRGB corners = corner_colors(mesh.mesh.triangles[t], colors);
      check(NMR::lib3mf_propertyhandler_setgradientcolor(handler.get(), index, &corners),
            handler.get(), "write_textured_3mf: lib3mf_propertyhandler_setgradientcolor");
    }
  }
  if (mesh.mesh.triangle_count() > 0) set_default_color(object, colors[mesh.mesh.triangles[0][0]]);
  add_build_item(model.get(), object);
  write_model(path, model);
}

}  // namespace countershade
