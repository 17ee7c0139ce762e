# Two libraries. `base`: what every library of ours uses (errors, run control, atomic files,
# the SQLite wrapper, small value types); it depends on no other folder of ours. `engine`: the
# geometry -- mesh I/O, preparation, ambient occlusion, scattering, counter-shading, previews,
# print sizing and estimates, packing parts into builds, and the pipeline that runs them. No networking here.
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET GLOBAL sqlite3)
# 3MF output: lib3mf 1.8 (Debian 12's lib3mf-dev). Found by hand rather than through its
# lib3MF.pc, whose Libs line also names -lzip, which only a static link needs and which the
# shared library already brings (linking it would need libzip-dev for nothing). GLOBAL so that
# the tests reading files back with lib3mf see the target too.
find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf REQUIRED)
find_library(LIB3MF_LIBRARY NAMES 3MF REQUIRED)
add_library(lib3mf::lib3mf UNKNOWN IMPORTED GLOBAL)
set_target_properties(lib3mf::lib3mf PROPERTIES IMPORTED_LOCATION "${LIB3MF_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${LIB3MF_INCLUDE_DIR}")

configure_file(base/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/engine/base/version.h @ONLY)

add_library(base STATIC
  base/atomic_file.cpp
  base/backoff.cpp
  base/errors.cpp
  base/run_control.cpp
  base/sqlite_database.cpp)
add_library(countershade::base ALIAS base)
target_include_directories(base PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_options(base PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(base PUBLIC Threads::Threads TBB::tbb PRIVATE PkgConfig::SQLITE3)

add_library(engine STATIC
  io/draco_reader.cpp
  io/image_reader.cpp
  io/mesh_reader.cpp
  io/obj_reader.cpp
  io/obj_writer.cpp
  io/off_reader.cpp
  io/output_format.cpp
  io/ply_header.cpp
  io/ply_reader.cpp
  io/ply_writer.cpp
  io/png_reader.cpp
  io/png_writer.cpp
  io/stl_reader.cpp
  io/textured_reader.cpp
  io/threemf_writer.cpp
  io/vrml_lexer.cpp
  io/vrml_reader.cpp
  io/vrml_writer.cpp
  printers/builtin_profiles.cpp
  printers/printer_profile.cpp
  geometry/prepare.cpp
  geometry/print_estimate.cpp
  geometry/print_size.cpp
  geometry/vertex_adjacency.cpp
  geometry/edge_refinement.cpp
  geometry/vertex_normals.cpp
  numerical/conjugate_gradient.cpp
  numerical/cotan_laplacian.cpp
  numerical/heat_polynomial.cpp
  numerical/scattering.cpp
  ao/ambient_occlusion.cpp
  ao/far_side.cpp
  ao/hemisphere_sampling.cpp
  ao/ray_scene.cpp
  shading/convexity_glow.cpp
  shading/counter_shading.cpp
  shading/detail_score.cpp
  shading/texture_sampling.cpp
  shading/texture_shading.cpp
  shading/thin_light.cpp
  packing/build_packer.cpp
  packing/build_report.cpp
  packing/voxel_grid.cpp
  calibration/calibration_plate.cpp
  calibration/homography.cpp
  calibration/plate_model.cpp
  calibration/plate_photo.cpp
  calibration/radius_fit.cpp
  preview/preview.cpp
  preview/preview_inputs.cpp
  preview/preview_texture_file.cpp
  preview/textured_appearance.cpp
  pipeline/enhance.cpp
  pipeline/enhance_report.cpp
  pipeline/params.cpp
  pipeline/texel_stage.cpp
  pipeline/texture_stage.cpp
  builds/pack_build.cpp)
add_library(countershade::engine ALIAS engine)
target_compile_options(engine PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(engine
  PUBLIC countershade::base nlohmann_json::nlohmann_json
  PRIVATE OpenMeshCore embree draco::draco Eigen3::Eigen PNG::PNG JPEG::JPEG assimp::assimp
    lib3mf::lib3mf)
