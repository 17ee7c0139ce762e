# The engine: mesh I/O, preparation, ambient occlusion, scattering, counter-shading,
# print sizing and estimates. No networking here.
file(GLOB ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(engine STATIC ${ENGINE_SOURCES})
add_library(countershade::engine ALIAS engine)
target_include_directories(engine PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(engine PRIVATE ${COUNTERSHADE_WARNINGS})
find_package(PNG REQUIRED)
target_link_libraries(engine
  PUBLIC nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenMeshCore embree draco::draco TBB::tbb Eigen3::Eigen PNG::PNG)
# draco's exported include path is not always set on Debian's package.
target_include_directories(engine SYSTEM PRIVATE /usr/include/draco)
