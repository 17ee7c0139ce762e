# The HTTP job service on Boost.Beast: library `server` (everything but main) and the thin
# executable countershade-server. The SQLite wrapper comes from printer/, whose spool shares
# the database file.
find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(OpenSSL REQUIRED)

add_library(server STATIC
  auth.cpp client_json.cpp config.cpp engine_adapter.cpp error_mapping.cpp event_hub.cpp event_stream.cpp
  http_session.cpp job_id.cpp job_queue.cpp job_service.cpp job_store.cpp listener.cpp log.cpp
  metrics.cpp multipart_parser.cpp page_files.cpp router.cpp server.cpp sha256.cpp upload_file.cpp
  upload_receiver.cpp url.cpp utf8.cpp)
add_library(countershade::server ALIAS server)
# Previews (issue 5): rendered off the I/O threads, cached in the job's folder.
target_sources(server PRIVATE preview_route.cpp preview_service.cpp)
# Printing (issue 4): the spooler in the server and its routes.
target_sources(server PRIVATE print_service.cpp printer_routes.cpp)
target_include_directories(server PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(server SYSTEM PUBLIC ${Boost_INCLUDE_DIRS})
target_compile_options(server PRIVATE ${COUNTERSHADE_WARNINGS})
target_compile_definitions(server PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW)
# The web page's files when neither the config nor an installed copy names them.
set_property(SOURCE page_files.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  COUNTERSHADE_WWW_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/www")
target_link_libraries(server
  PUBLIC countershade::api countershade::engine countershade::printer Boost::system
         Threads::Threads
  PRIVATE OpenSSL::Crypto)

add_executable(countershade-server main.cpp)
target_compile_options(countershade-server PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(countershade-server PRIVATE countershade::server)

include(GNUInstallDirs)
install(TARGETS countershade-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY www/ DESTINATION ${CMAKE_INSTALL_DATADIR}/countershade/www)
