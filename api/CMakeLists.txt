# The REST contract: openapi.yaml and the C++ types of its JSON documents, shared by the server
# and its tests. No I/O here.
set(COUNTERSHADE_OPENAPI_FILE ${CMAKE_CURRENT_SOURCE_DIR}/openapi.yaml CACHE INTERNAL "")
# The document is compiled in, so the server serves exactly the contract it was built with.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS openapi.yaml)
file(READ openapi.yaml OPENAPI_TEXT)
configure_file(openapi_document.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp @ONLY)

add_library(api STATIC build.cpp job.cpp error_body.cpp job_list.cpp job_event.cpp printer_model.cpp spool_entry.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp)
add_library(countershade::api ALIAS api)
target_include_directories(api PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(api PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(api PUBLIC nlohmann_json::nlohmann_json)
