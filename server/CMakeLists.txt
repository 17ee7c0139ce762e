# The HTTP job service on Boost.Beast: library `server` (everything but main) and the thin
# executable countershade-server. jobs/ is the job service (store, queue, workers, events,
# the engine and spooler behind it), free of HTTP; http/ speaks HTTP and maps onto it;
# storage/ is RAII over libpq for the PostgreSQL store.
find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(OpenSSL REQUIRED)
# The PostgreSQL store (storage/, jobs/pg_job_store.cpp): Debian's libpq-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET GLOBAL libpq)
# Bundles uploaded as a ZIP and the result.zip download (jobs/zip_upload.cpp): Debian's libzip-dev.
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET GLOBAL libzip)

add_library(server STATIC
  config.cpp
  log.cpp
  server.cpp
  utf8.cpp
  jobs/auto_print_retries.cpp
  jobs/attempt_dirs.cpp
  jobs/auto_batcher.cpp
  jobs/build_service.cpp
  jobs/sqlite_build_store.cpp
  jobs/pg_build_store.cpp
  jobs/open_build_store.cpp
  jobs/bundle_main.cpp
  jobs/client_paths.cpp
  jobs/disk_usage.cpp
  jobs/durable_commit.cpp
  jobs/engine_adapter.cpp
  jobs/event_hub.cpp
  jobs/job_failure.cpp
  jobs/job_id.cpp
  jobs/job_input.cpp
  jobs/job_queue.cpp
  jobs/job_service.cpp
  jobs/job_store.cpp
  jobs/metrics.cpp
  jobs/open_job_store.cpp
  jobs/pg_job_store.cpp
  jobs/pg_spool_store.cpp
  jobs/pg_state_rows.cpp
  jobs/preview_service.cpp
  jobs/print_service.cpp
  jobs/printer_profiles.cpp
  jobs/printer_radius.cpp
  jobs/result_files.cpp
  jobs/result_zip.cpp
  jobs/retention.cpp
  jobs/service_error.cpp
  jobs/sqlite_job_store.cpp
  jobs/state_events.cpp
  jobs/store_event_relay.cpp
  jobs/store_worker.cpp
  jobs/task_pool.cpp
  jobs/tombstones.cpp
  jobs/upload_file.cpp
  jobs/zip_upload.cpp
  storage/pg_array.cpp
  storage/pg_connection.cpp
  storage/pg_error.cpp
  storage/pg_listener.cpp
  storage/pg_migrations.cpp
  storage/pg_printer_locks.cpp
  storage/pg_result.cpp
  storage/pg_transaction.cpp
  storage/pg_url.cpp
  http/auth.cpp
  http/build_routes.cpp
  http/client_json.cpp
  http/error_mapping.cpp
  http/event_stream.cpp
  http/http_session.cpp
  http/idle_connections.cpp
  http/listener.cpp
  http/multipart_parser.cpp
  http/page_files.cpp
  http/preview_route.cpp
  http/printer_routes.cpp
  http/router.cpp
  http/sha256.cpp
  http/upload_receiver.cpp
  http/url.cpp)
add_library(countershade::server ALIAS server)
target_include_directories(server SYSTEM PUBLIC ${Boost_INCLUDE_DIRS})
target_compile_options(server PRIVATE ${COUNTERSHADE_WARNINGS})
target_compile_definitions(server PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW)
# The web page's files when neither the config nor an installed copy names them.
set_property(SOURCE http/page_files.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  COUNTERSHADE_WWW_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/www")
target_link_libraries(server
  PUBLIC countershade::api countershade::engine countershade::printer Boost::system
         Threads::Threads
  PRIVATE OpenSSL::Crypto PkgConfig::LIBPQ PkgConfig::LIBZIP)

add_executable(countershade-server main.cpp)
target_compile_options(countershade-server PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(countershade-server PRIVATE countershade::server)

include(GNUInstallDirs)
install(TARGETS countershade-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY www/ DESTINATION ${CMAKE_INSTALL_DATADIR}/countershade/www)
