# Server tests: units of the HTTP pieces (http/), then the real server in-process on an
# ephemeral loopback port or as a child process, spoken to over real HTTP (http/ for the
# protocol, attacks and page files; jobs/ for the job lifecycle, store, recovery, previews
# and printing).
add_executable(server_tests
  config_docs_test.cpp
  http/attack_auth_test.cpp
  http/attack_connection_test.cpp
  http/attack_input_test.cpp
  http/bundle_upload_test.cpp
  http/error_mapping_test.cpp
  http/graceful_stop_test.cpp
  http/http_errors_test.cpp
  http/multipart_chunking_test.cpp
  http/page_test.cpp
  http/units_test.cpp
  http/upload_commit_test.cpp
  http/zip_attack_test.cpp
  jobs/auto_batch_test.cpp
  jobs/builds_test.cpp
  jobs/client_paths_test.cpp
  jobs/durable_commit_test.cpp
  jobs/lifecycle_test.cpp
  jobs/preview_test.cpp
  jobs/printer_profiles_test.cpp
  jobs/printer_radius_test.cpp
  jobs/printing_test.cpp
  jobs/recovery_test.cpp
  jobs/retention_test.cpp
  jobs/spool_json_test.cpp
  jobs/task_pool_test.cpp
  support/http_client.cpp
  support/pg_cluster.cpp
  support/raw_connection.cpp
  support/test_server.cpp
  support/zip_bytes.cpp)
target_include_directories(server_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(server_tests PRIVATE ${COUNTERSHADE_TEST_OPTIONS})
target_link_libraries(server_tests PRIVATE countershade::server test_support GTest::gtest_main
                                           PkgConfig::LIBZIP)
target_compile_definitions(server_tests PRIVATE
  COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}"
  COUNTERSHADE_OPENAPI_FILE="${COUNTERSHADE_OPENAPI_FILE}"
  COUNTERSHADE_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/deploy/countershade-server.example.json"
  COUNTERSHADE_SERVER="$<TARGET_FILE:countershade-server>")
add_dependencies(server_tests countershade-server)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS server)
# The same server suites on the PostgreSQL store (one fixture, two stores: test_config gives each
# data dir a schema of a throwaway cluster, and a child server gets the same store), two entries
# that ctest -j runs side by side, each on its own cluster. Skipped, saying why, without
# PostgreSQL's binaries. The job API (about 90 s), then builds, auto-batching and the HTTP attack
# and page tests that upload (about 60 s). Left out: the units that meet no store (durable_commit
# gives it fake commits), and the connection-level attacks and slow readers (15 s of sockets, no
# job: they pass on PostgreSQL too).
add_test(NAME server_tests.postgresql
         COMMAND server_tests
                 "--gtest_filter=Lifecycle.*:Recovery.*:Retention.*:Printing.*:PrintingProcess.*:Previews.*:UploadCommit.*:GracefulStop.*:HttpErrors.*")
add_test(NAME server_tests.postgresql.builds_http
         COMMAND server_tests
                 "--gtest_filter=Builds.*:AutoBatch.*:AuthAttacks.*:InputAttacks.*:PageFiles.*")
set_tests_properties(server_tests.postgresql server_tests.postgresql.builds_http PROPERTIES
                     TIMEOUT 300 LABELS "server;store"
                     ENVIRONMENT COUNTERSHADE_TEST_STORE=postgresql
                     SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

# The job store on both stores (SQLite, and PostgreSQL on a throwaway cluster that
# support/pg_cluster.h starts with initdb and pg_ctl) and the libpq wrapper. One ctest entry
# for the whole binary rather than one per test: every process starts its own cluster (about
# 1.5 s), so one run of all the tests pays for one cluster.
add_executable(store_tests
  jobs/pg_build_store_test.cpp
  jobs/pg_claims_test.cpp
  jobs/store_api_nodes_test.cpp
  jobs/store_chaos_test.cpp
  jobs/store_nodes_test.cpp
  jobs/store_outage_test.cpp
  jobs/store_queue_test.cpp
  jobs/store_worker_test.cpp
  storage/pg_connection_test.cpp
  storage/pg_printer_locks_test.cpp
  storage/pg_spool_store_test.cpp
  support/http_client.cpp
  support/job_results.cpp
  support/pg_cluster.cpp
  support/sample_job.cpp
  support/test_server.cpp)
target_include_directories(store_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(store_tests PRIVATE ${COUNTERSHADE_TEST_OPTIONS})
target_link_libraries(store_tests PRIVATE countershade::server test_support GTest::gtest_main)
# The nodes test runs the server binary, as several processes.
target_compile_definitions(store_tests PRIVATE
  COUNTERSHADE_SERVER="$<TARGET_FILE:countershade-server>")
add_dependencies(store_tests countershade-server)
add_test(NAME store_tests COMMAND store_tests --gtest_filter=-StoreChaos*)
set_tests_properties(store_tests PROPERTIES TIMEOUT 300 LABELS server)
# The chaos test of several nodes (kills, stalls and an API restart under 60 jobs), its own
# entry: about a minute and a half, and its figures on its output.
add_test(NAME faults.store_chaos COMMAND store_tests --gtest_filter=StoreChaos*)
set_tests_properties(faults.store_chaos PROPERTIES TIMEOUT 240 LABELS "faults;store"
                     SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

# ctest -j starts the entries of highest COST first; with no record of earlier runs (a fresh
# clone, as in CI) COST is all it has. Without it these start last, in the order above, and
# mostly wait on PostgreSQL and server processes side by side: in a ctest -j2 of the whole suite
# (2026-12-25, 298 s) the cores were a third busy for 100 s of it. Started first, they wait beside
# the CPU-bound suites instead. COST: their seconds in that run.
set_tests_properties(server_tests.postgresql PROPERTIES COST 89)
set_tests_properties(faults.store_chaos PROPERTIES COST 71)
set_tests_properties(store_tests PROPERTIES COST 41)
set_tests_properties(server_tests.postgresql.builds_http PROPERTIES COST 34)
