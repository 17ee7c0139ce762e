# Spooler tests: the SQLite wrapper, configuration, the queue, the hot-folder and USB backends.
add_executable(printer_tests
  sqlite_database_test.cpp)
target_compile_options(printer_tests PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(printer_tests PRIVATE countershade::printer GTest::gtest_main PkgConfig::SQLITE3)
gtest_discover_tests(printer_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS printer)
