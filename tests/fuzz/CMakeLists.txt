# libFuzzer targets, one per parser of untrusted bytes. Configured only with
# -DCOUNTERSHADE_BUILD_FUZZERS=ON under clang (see the root CMakeLists.txt); run them with
# tests/fuzz/run.sh. The fuzzers compile only the sources they exercise: the mesh readers and
# the parameter schema (with the printer model it checks layers against) out of the engine (not
# its ray tracing, solvers and previews), and the multipart and device-ID parsers, which depend
# on nothing, without the server and printer libraries (Beast, SQLite, libusb). That keeps the
# instrumented build to a minute or two.

set(ENGINE ${PROJECT_SOURCE_DIR}/engine)
add_library(fuzz_engine_io STATIC
  ${ENGINE}/io/mesh_reader.cpp ${ENGINE}/io/ply_header.cpp ${ENGINE}/io/ply_reader.cpp
  ${ENGINE}/io/obj_reader.cpp
  ${ENGINE}/io/off_reader.cpp ${ENGINE}/io/stl_reader.cpp ${ENGINE}/io/draco_reader.cpp
  ${ENGINE}/io/vrml_lexer.cpp ${ENGINE}/io/vrml_reader.cpp
  ${ENGINE}/base/errors.cpp ${ENGINE}/base/run_control.cpp ${ENGINE}/pipeline/params.cpp
  ${ENGINE}/geometry/print_estimate.cpp ${ENGINE}/geometry/vertex_adjacency.cpp
  ${ENGINE}/shading/counter_shading.cpp ${ENGINE}/printers/printer_profile.cpp
  ${ENGINE}/printers/builtin_profiles.cpp ${ENGINE}/io/output_format.cpp)
target_include_directories(fuzz_engine_io PUBLIC ${PROJECT_SOURCE_DIR}
                                                 ${PROJECT_BINARY_DIR}/engine/generated)
target_compile_options(fuzz_engine_io PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(fuzz_engine_io PUBLIC nlohmann_json::nlohmann_json Threads::Threads
                                      PRIVATE draco::draco TBB::tbb)

function(countershade_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${COUNTERSHADE_WARNINGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
endfunction()

foreach(format ply obj off stl drc wrl)
  countershade_fuzzer(fuzz_${format} LIBS fuzz_engine_io)
endforeach()
countershade_fuzzer(fuzz_params LIBS fuzz_engine_io)
countershade_fuzzer(fuzz_multipart SOURCES ${PROJECT_SOURCE_DIR}/server/http/multipart_parser.cpp)
countershade_fuzzer(fuzz_device_id SOURCES ${PROJECT_SOURCE_DIR}/printer/backends/device_id.cpp)

add_custom_target(fuzzers DEPENDS fuzz_ply fuzz_obj fuzz_off fuzz_stl fuzz_drc fuzz_wrl fuzz_params
                                  fuzz_multipart fuzz_device_id)
