find_package(GTest REQUIRED)
find_package(ZLIB REQUIRED)  # the 3MF test inflates the ZIP by hand
include(GoogleTest)

# Where the shared sample scans live (../shared/meshes beside the clone); tests that need them
# skip with a clear message when it is absent.
get_filename_component(COUNTERSHADE_SHARED_MESHES "${PROJECT_SOURCE_DIR}/../shared/meshes" ABSOLUTE)

# Test code is set-up and assertions, compiled at -O1 in the optimised builds: the GoogleTest-,
# Beast- and JSON-heavy test files then build in about half the CPU time of -O2 (measured on
# http_errors_test.cpp: 27.8 s at -O2 -g, 11.9 s at -O1 -g1), while the engine, server and
# printer libraries under test keep the build's own flags.
set(COUNTERSHADE_TEST_OPTIONS ${COUNTERSHADE_WARNINGS} $<$<CONFIG:Release,RelWithDebInfo>:-O1>)

# Shared helpers: generated meshes with known answers (planes, spheres, pits, walls), readers of
# the PNG and mesh files the engine writes, and a fresh temporary folder per test.
add_library(test_support STATIC support/test_meshes.cpp support/test_dirs.cpp
  support/textured_fixtures.cpp support/triangle_distance.cpp)
target_include_directories(test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(test_support PRIVATE ${COUNTERSHADE_TEST_OPTIONS})
target_link_libraries(test_support PUBLIC countershade::engine GTest::gtest)

# countershade_test(NAME LABEL [RUNS_CLI] SOURCES ... [LIBS ...]): one GoogleTest executable,
# its tests discovered into ctest under LABEL (the source folder it mirrors). RUNS_CLI: the
# tests run the countershade binary (COUNTERSHADE_CLI), which is then built first; the engine's
# suites do not wait for the CLI and the printer library (CI's sanitizer build skips both).
function(countershade_test name label)
  cmake_parse_arguments(T "RUNS_CLI" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_compile_options(${name} PRIVATE ${COUNTERSHADE_TEST_OPTIONS})
  target_link_libraries(${name} PRIVATE test_support GTest::gtest_main GTest::gmock ${T_LIBS})
  target_compile_definitions(${name} PRIVATE
    COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}")
  if(T_RUNS_CLI)
    target_compile_definitions(${name} PRIVATE COUNTERSHADE_CLI="$<TARGET_FILE:countershade>")
    add_dependencies(${name} countershade)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${label})
endfunction()

countershade_test(base_tests engine/base LIBS PkgConfig::SQLITE3 SOURCES
  engine/base/atomic_file_test.cpp
  engine/base/backoff_test.cpp
  engine/base/sqlite_database_test.cpp)
countershade_test(io_tests engine/io LIBS draco::draco PNG::PNG lib3mf::lib3mf ZLIB::ZLIB SOURCES
  engine/io/corrupt_input_test.cpp
  engine/io/draco_reader_test.cpp
  engine/io/image_reader_test.cpp
  engine/io/malformed_input_test.cpp
  engine/io/mesh_reader_test.cpp
  engine/io/mesh_writer_test.cpp
  engine/io/obj_writer_test.cpp
  engine/io/output_format_test.cpp
  engine/io/ply_reader_test.cpp
  engine/io/png_reader_test.cpp
  engine/io/png_writer_test.cpp
  engine/io/stl_reader_test.cpp
  engine/io/text_formats_test.cpp
  engine/io/textured_reader_test.cpp
  engine/io/threemf_writer_test.cpp
  engine/io/vrml_reader_test.cpp)
countershade_test(printers_tests engine/printers SOURCES
  engine/printers/builtin_profiles_test.cpp
  engine/printers/printer_profile_test.cpp)
countershade_test(geometry_tests engine/geometry SOURCES
  engine/geometry/edge_refinement_test.cpp
  engine/geometry/large_mesh_timing_test.cpp
  engine/geometry/prepare_test.cpp
  engine/geometry/print_estimate_test.cpp
  engine/geometry/print_size_test.cpp
  engine/geometry/vertex_adjacency_test.cpp)
countershade_test(numerical_tests engine/numerical SOURCES
  engine/numerical/conjugate_gradient_test.cpp
  engine/numerical/heat_diffusion_test.cpp
  engine/numerical/heat_polynomial_test.cpp
  engine/numerical/laplacian_diffusion_test.cpp)
countershade_test(ao_tests engine/ao SOURCES
  engine/ao/ambient_occlusion_test.cpp
  engine/ao/far_side_test.cpp
  engine/ao/fewer_rays_test.cpp
  engine/ao/hemisphere_sampling_test.cpp
  engine/ao/ray_scene_test.cpp)
countershade_test(shading_tests engine/shading SOURCES
  engine/shading/convexity_glow_test.cpp
  engine/shading/counter_shading_test.cpp
  engine/shading/detail_score_test.cpp
  engine/shading/texture_shading_test.cpp
  engine/shading/thin_light_test.cpp)
countershade_test(packing_tests engine/packing SOURCES
  engine/packing/build_packer_test.cpp
  engine/packing/voxel_grid_test.cpp)
countershade_test(builds_tests engine/builds LIBS PNG::PNG SOURCES
  engine/builds/pack_build_test.cpp)
countershade_test(calibration_tests engine/calibration SOURCES
  engine/calibration/calibration_plate_test.cpp
  engine/calibration/plate_photo_test.cpp
  engine/calibration/radius_fit_test.cpp)
countershade_test(preview_tests engine/preview LIBS PNG::PNG SOURCES
  engine/preview/preview_inputs_test.cpp
  engine/preview/preview_test.cpp
  engine/preview/textured_preview_test.cpp)
countershade_test(pipeline_tests engine/pipeline SOURCES
  engine/pipeline/enhance_report_test.cpp
  engine/pipeline/enhance_test.cpp
  engine/pipeline/params_test.cpp
  engine/pipeline/texel_stage_test.cpp
  engine/pipeline/texture_stage_test.cpp)
# The command line as a process: enhance, info, preview, printers, print and calibrate.
countershade_test(cli_tests cli RUNS_CLI LIBS PNG::PNG SOURCES
  cli/calibrate_cli_test.cpp
  cli/cli_test.cpp
  cli/format_cli_test.cpp
  cli/pack_cli_test.cpp
  cli/preview_cli_test.cpp
  cli/print_cli_test.cpp
  cli/texture_cli_test.cpp)

if(COUNTERSHADE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
add_subdirectory(printer)
add_subdirectory(server)
add_subdirectory(api)
add_subdirectory(web)
add_subdirectory(faults)
add_subdirectory(layout)

# Deployment files (deploy/): the systemd unit, checked with systemd's tools.
add_subdirectory(deploy)
