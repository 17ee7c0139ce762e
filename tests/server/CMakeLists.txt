# Server tests: units of the HTTP pieces, then the real server in-process on an ephemeral
# loopback port, spoken to over real HTTP.
file(GLOB SERVER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(server_tests ${SERVER_TEST_SOURCES} support/http_client.cpp support/test_server.cpp
  support/raw_connection.cpp)
target_include_directories(server_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(server_tests PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(server_tests PRIVATE countershade::server test_support GTest::gtest_main)
target_compile_definitions(server_tests PRIVATE
  COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}"
  COUNTERSHADE_OPENAPI_FILE="${COUNTERSHADE_OPENAPI_FILE}"
  COUNTERSHADE_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/deploy/countershade-server.example.json"
  COUNTERSHADE_SERVER="$<TARGET_FILE:countershade-server>")
add_dependencies(server_tests countershade-server)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS server)
