# The `countershade` command line: a thin layer over the engine (and the spooler when built).
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(countershade ${CLI_SOURCES})
target_compile_options(countershade PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(countershade PRIVATE countershade::engine)
if(TARGET countershade::printer)
  target_link_libraries(countershade PRIVATE countershade::printer)
  target_compile_definitions(countershade PRIVATE COUNTERSHADE_WITH_PRINTER=1)
endif()
