// Textured scans: the same hand-made model as OBJ + MTL, PLY, glTF and GLB reads back as the
// same triangles, texture coordinates and texels; several materials keep their own images; a
// missing image is an error naming it and the line that named it; Debian's assimp test models
// read when installed.
#include "engine/io/textured_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "engine/base/errors.h"
#include "support/test_dirs.h"
#include "support/textured_fixtures.h"

namespace countershade {
namespace {

using ::testing::HasSubstr;
using testing::TexturedFixture;

const std::filesystem::path kModels = "/usr/share/assimp/models";

/// Each triangle as its three (position, uv) corners, in a canonical rotation, with its
/// material's image: comparable across readers that order vertices and faces differently.
using Corner = std::array<float, 5>;
using Face = std::array<Corner, 3>;
std::map<Face, const Image*> faces_of(const TexturedMesh& m) {
  std::map<Face, const Image*> faces;
  for (std::size_t t = 0; t < m.mesh.triangle_count(); ++t) {
    Face face;
    for (int c = 0; c < 3; ++c) {
      const Vec3f& p = m.mesh.positions[m.mesh.triangles[t][static_cast<std::size_t>(c)]];
      const TexCoord& uv = m.corner_uv[t][static_cast<std::size_t>(c)];
      face[static_cast<std::size_t>(c)] = {p.x, p.y, p.z, uv.u, uv.v};
    }
    std::rotate(face.begin(), std::min_element(face.begin(), face.end()), face.end());
    const auto& material = m.materials[m.face_material[t]];
    faces[face] = material.image ? &m.images[*material.image].pixels : nullptr;
  }
  return faces;
}

void expect_same_model(const TexturedMesh& read, const TexturedMesh& expected) {
  ASSERT_EQ(read.mesh.triangle_count(), expected.mesh.triangle_count());
  EXPECT_EQ(read.mesh.vertex_count(), expected.mesh.vertex_count()) << "welded by position";
  const auto got = faces_of(read);
  const auto want = faces_of(expected);
  ASSERT_EQ(got.size(), want.size());
  for (auto g = got.begin(), w = want.begin(); g != got.end(); ++g, ++w) {
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 5; ++k)
        EXPECT_NEAR(g->first[static_cast<std::size_t>(c)][static_cast<std::size_t>(k)],
                    w->first[static_cast<std::size_t>(c)][static_cast<std::size_t>(k)], 1e-6f);
    ASSERT_NE(g->second, nullptr);
    EXPECT_TRUE(*g->second == *w->second) << "texels of the face's image";
  }
}

class TexturedReader : public testing::TempDirTest {};

TEST_F(TexturedReader, ObjPlyGltfAndGlbReadAsTheSameModel) {
  const TexturedFixture fixture = TexturedFixture::bumpy_square();
  for (const auto& file : {fixture.write_obj(dir_), fixture.write_ply(dir_),
                           fixture.write_gltf(dir_), fixture.write_glb(dir_)}) {
    SCOPED_TRACE(file.filename().string());
    EXPECT_TRUE(has_texture_references(file));
    const TexturedRead read = read_textured_mesh(file);
    EXPECT_EQ(read.format, file.extension().string().substr(1));
    expect_same_model(read.textured, fixture.model);
  }
}

TEST_F(TexturedReader, PlyTexturesAsSTAndPerFaceTexcoordRead) {
  const TexturedFixture fixture = TexturedFixture::bumpy_square();
  for (const auto uv : {TexturedFixture::PlyUv::st, TexturedFixture::PlyUv::face_texcoord}) {
    SCOPED_TRACE(static_cast<int>(uv));
    const auto file = fixture.write_ply(dir_, uv);
    EXPECT_TRUE(has_texture_references(file));
    expect_same_model(read_textured_mesh(file).textured, fixture.model);
  }
}

TEST_F(TexturedReader, ABrokenGltfIsAFormatErrorNamingIt) {
  const auto file = write_file("broken.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
  try {
    read_textured_mesh(file);
    FAIL() << "no error";
  } catch (const MeshFormatError& e) {
    EXPECT_THAT(e.what(), HasSubstr("broken.gltf: assimp cannot read it"));
  }
}

TEST_F(TexturedReader, SeveralMaterialsKeepTheirOwnImages) {
  const TexturedFixture fixture = TexturedFixture::bumpy_square(8, 2);
  for (const auto& file : {fixture.write_obj(dir_), fixture.write_gltf(dir_)}) {
    SCOPED_TRACE(file.filename().string());
    const TexturedRead read = read_textured_mesh(file);
    EXPECT_EQ(read.textured.images.size(), 2u);
    expect_same_model(read.textured, fixture.model);
  }
}

TEST_F(TexturedReader, AnUntexturedObjTakesThePlainReader) {
  const auto file = write_file("plain.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_FALSE(has_texture_references(file));
}

TEST_F(TexturedReader, AnObjWhoseMtlIsNotBesideItIsReadAsGeometry) {
  // An upload stored alone (the server keeps only the main file): the plain reader, as before.
  const auto obj = TexturedFixture::bumpy_square().write_obj(dir_);
  std::filesystem::remove(dir_ / "square.mtl");
  EXPECT_FALSE(has_texture_references(obj));
}

TEST_F(TexturedReader, AMissingImageNamesItAndTheMtlLine) {
  const auto obj = TexturedFixture::bumpy_square().write_obj(dir_);
  std::filesystem::remove(dir_ / "checker0.png");
  try {
    read_textured_mesh(obj);
    FAIL() << "no error";
  } catch (const TextureImageError& e) {
    EXPECT_EQ(e.image(), "checker0.png");
    EXPECT_EQ(e.where().file, "square.mtl");
    EXPECT_EQ(e.where().line, 3u);
    EXPECT_THAT(e.what(), HasSubstr("square.mtl:3: map_Kd of material 'checker0': image "
                                    "'checker0.png'"));
    EXPECT_THAT(e.what(), HasSubstr("does not exist"));
  }
}

TEST_F(TexturedReader, AMissingGltfImageNamesItsUriLine) {
  const auto gltf = TexturedFixture::bumpy_square().write_gltf(dir_);
  std::filesystem::remove(dir_ / "checker0.png");
  try {
    read_textured_mesh(gltf);
    FAIL() << "no error";
  } catch (const TextureImageError& e) {
    EXPECT_EQ(e.where().file, "square.gltf");
    EXPECT_TRUE(e.where().line.has_value());
    EXPECT_THAT(e.what(), HasSubstr("baseColorTexture of material 'checker0'"));
  }
}

TEST_F(TexturedReader, AnUnreadableImageSaysWhy) {
  const auto ply = TexturedFixture::bumpy_square().write_ply(dir_);
  write_file("checker0.png", "not an image");
  try {
    read_textured_mesh(ply);
    FAIL() << "no error";
  } catch (const TextureImageError& e) {
    EXPECT_EQ(e.where().file, "square.ply");
    EXPECT_EQ(e.where().line, 3u);
    EXPECT_THAT(e.what(), HasSubstr("not a PNG or JPEG image"));
  }
}

TEST(TexturedTestModels, SpiderObjReadsWithItsFiveJpegs) {
  const auto spider = kModels / "OBJ/spider.obj";
  if (!std::filesystem::exists(spider))
    GTEST_SKIP() << spider << " is absent (Debian package assimp-testmodels)";
  ASSERT_TRUE(has_texture_references(spider));
  const TexturedRead read = read_textured_mesh(spider);
  EXPECT_EQ(read.textured.images.size(), 5u);
  EXPECT_GT(read.textured.mesh.triangle_count(), 1000u);
}

TEST(TexturedTestModels, BoxTexturedAsGltfGlbAndEmbeddedAgree) {
  const auto gltf = kModels / "glTF2/BoxTextured-glTF/BoxTextured.gltf";
  const auto glb = kModels / "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb";
  const auto embedded = kModels / "glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf";
  for (const auto& path : {gltf, glb, embedded})
    if (!std::filesystem::exists(path))
      GTEST_SKIP() << path << " is absent (Debian package assimp-testmodels)";
  const TexturedRead reference = read_textured_mesh(gltf);
  ASSERT_EQ(reference.textured.images.size(), 1u);
  EXPECT_EQ(reference.textured.mesh.triangle_count(), 12u);
  for (const auto& path : {glb, embedded}) {
    SCOPED_TRACE(path.string());
    expect_same_model(read_textured_mesh(path).textured, reference.textured);
  }
}

}  // namespace
}  // namespace countershade
