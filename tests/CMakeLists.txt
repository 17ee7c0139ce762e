find_package(GTest REQUIRED)
include(GoogleTest)

# Where the shared sample scans live (../shared/meshes beside the clone); tests that need them
# skip with a clear message when it is absent.
get_filename_component(COUNTERSHADE_SHARED_MESHES "${PROJECT_SOURCE_DIR}/../shared/meshes" ABSOLUTE)

# Generated meshes with known answers (planes, spheres, pits, walls), shared by tests and benchmarks.
add_library(test_support STATIC support/test_meshes.cpp)
target_include_directories(test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(test_support PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(test_support PUBLIC countershade::engine)

# countershade_test(NAME DIR [LIBS ...]): every DIR/*_test.cpp in one GoogleTest executable.
function(countershade_test name dir)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_compile_options(${name} PRIVATE ${COUNTERSHADE_WARNINGS})
  target_link_libraries(${name} PRIVATE test_support GTest::gtest_main GTest::gmock ${T_LIBS})
  target_compile_definitions(${name} PRIVATE
    COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}"
    COUNTERSHADE_CLI="$<TARGET_FILE:countershade>")
  add_dependencies(${name} countershade)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${dir})
endfunction()

countershade_test(io_tests engine/io LIBS draco::draco)
countershade_test(ao_tests engine/ao)
countershade_test(geometry_tests engine/geometry)
countershade_test(pipeline_tests engine/pipeline)
countershade_test(preview_tests engine/preview)
if(TARGET io_tests)
  target_include_directories(io_tests SYSTEM PRIVATE /usr/include/draco)
endif()

if(COUNTERSHADE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
foreach(sub server printer web faults)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# Deployment files (deploy/): the systemd unit, checked with systemd's tools.
add_subdirectory(deploy)
