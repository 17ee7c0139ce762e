# Spooler tests: the SQLite wrapper, configuration, the device-ID parser, the queue and the
# hot-folder backend (printer_tests), and the USB backend against a umockdev-emulated printer
# (printer_usb_tests, run under umockdev-wrapper so libusb sees the mocked device).
add_executable(printer_tests
  device_id_test.cpp
  hotfolder_test.cpp
  printer_config_test.cpp
  spooler_test.cpp
  sqlite_database_test.cpp
  test_dirs.cpp)
target_compile_options(printer_tests PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(printer_tests PRIVATE countershade::printer GTest::gtest_main PkgConfig::SQLITE3)
gtest_discover_tests(printer_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS printer)

find_package(PkgConfig REQUIRED)
find_program(UMOCKDEV_WRAPPER umockdev-wrapper)
pkg_check_modules(UMOCKDEV IMPORTED_TARGET umockdev-1.0)
if(UMOCKDEV_WRAPPER AND UMOCKDEV_FOUND)
  add_executable(printer_usb_tests
    mock_usb_printer.cpp
    test_dirs.cpp
    usb_backend_test.cpp)
  target_compile_options(printer_usb_tests PRIVATE ${COUNTERSHADE_WARNINGS})
  target_link_libraries(printer_usb_tests PRIVATE
    countershade::printer GTest::gtest_main PkgConfig::UMOCKDEV PkgConfig::LIBUSB)
  # umockdev-wrapper preloads libumockdev-preload.so, which redirects /sys and /dev into the
  # testbed and forwards the usbdevfs ioctls to the mock's handler.
  set_target_properties(printer_usb_tests PROPERTIES CROSSCOMPILING_EMULATOR ${UMOCKDEV_WRAPPER})
  gtest_discover_tests(printer_usb_tests DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 120 LABELS printer RUN_SERIAL TRUE)
else()
  message(STATUS "printer: umockdev not found, USB backend tests are not built")
endif()

# The CLI's printers/print subcommands as processes.
if(TARGET countershade)
  add_executable(printer_cli_tests print_cli_test.cpp test_dirs.cpp)
  target_compile_options(printer_cli_tests PRIVATE ${COUNTERSHADE_WARNINGS})
  target_link_libraries(printer_cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(printer_cli_tests PRIVATE COUNTERSHADE_CLI="$<TARGET_FILE:countershade>")
  add_dependencies(printer_cli_tests countershade)
  gtest_discover_tests(printer_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS printer)
endif()
