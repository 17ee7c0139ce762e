cmake_minimum_required(VERSION 3.25)
project(countershade VERSION 0.1.0 LANGUAGES C CXX)

# Counter-shading of scanned meshes for colour powder printers (ZCorp Z450).
# Libraries: base and engine (engine/), api, printer, server; the executables countershade
# (cli/) and countershade-server (server/main.cpp) are thin front ends on top.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # Ray casting and the sparse solves are unusable at -O0; default to an optimised build.
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(COUNTERSHADE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(COUNTERSHADE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(COUNTERSHADE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(COUNTERSHADE_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)

set(COUNTERSHADE_WARNINGS -Wall -Wextra -Wpedantic)
if(COUNTERSHADE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(COUNTERSHADE_BUILD_FUZZERS)
  # A configuration of its own (e.g. build-fuzz): every library gets libFuzzer's coverage
  # instrumentation and the sanitizers, so the normal gcc build is untouched.
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "COUNTERSHADE_BUILD_FUZZERS needs clang's libFuzzer, but the C++ "
                        "compiler is ${CMAKE_CXX_COMPILER_ID}. Configure a separate build dir "
                        "with -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ (Debian "
                        "packages clang and libclang-rt-14-dev).")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(embree 3 REQUIRED)
find_package(draco REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(assimp 5 REQUIRED)
find_package(PkgConfig REQUIRED)

add_subdirectory(engine)
add_subdirectory(api)
add_subdirectory(printer)
add_subdirectory(server)
add_subdirectory(cli)

# `cmake --install build` (prefix /usr/local by default) gives the layout deploy/countershade.service
# expects: bin/countershade-server (server/), bin/countershade, the web page under
# share/countershade/www, and the deployment files to copy into /etc under share/countershade/deploy.
include(GNUInstallDirs)
# countershade@.service, one node of a shared PostgreSQL store with its role as the instance
# (countershade@api, countershade@worker; README "Running on several machines"): the same
# hardened unit with --role %i, made from deploy/countershade.service so the two never drift.
file(READ deploy/countershade.service COUNTERSHADE_UNIT)
string(REGEX REPLACE "\n(ExecStart=[^\n]*)" "\n\\1 --role %i" COUNTERSHADE_UNIT
       "${COUNTERSHADE_UNIT}")
string(REGEX REPLACE "\n(Description=[^\n]*)" "\n\\1, role %i" COUNTERSHADE_UNIT
       "${COUNTERSHADE_UNIT}")
string(PREPEND COUNTERSHADE_UNIT
       "# Made by CMakeLists.txt from deploy/countershade.service (edit that one): the instance is\n"
       "# the node's role, e.g. systemctl enable --now countershade@worker.\n")
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/deploy/countershade@.service
     CONTENT "${COUNTERSHADE_UNIT}" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS deploy/countershade.service)
install(FILES ${PROJECT_BINARY_DIR}/deploy/countershade@.service
        DESTINATION ${CMAKE_INSTALL_DATADIR}/countershade/deploy)
install(FILES deploy/countershade.service deploy/countershade.sysusers
              deploy/60-countershade-printer.rules deploy/countershade-server.example.json
              deploy/config.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/countershade/deploy)
install(PROGRAMS deploy/backup.sh deploy/restore.sh deploy/data_dir_checks.sh
        DESTINATION ${CMAKE_INSTALL_DATADIR}/countershade/deploy)

if(COUNTERSHADE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COUNTERSHADE_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
