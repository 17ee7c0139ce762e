# Spooler tests: configuration, the device-ID parser, the hot-folder backend and the queue
# (printer_tests), and the USB backend against a umockdev-emulated printer (printer_usb_tests,
# run under umockdev-wrapper so libusb sees the mocked device).
add_executable(printer_tests
  printer_config_test.cpp
  backends/device_id_test.cpp
  backends/hotfolder_test.cpp
  spool/job_ticket_test.cpp
  spool/spooler_test.cpp)
target_compile_options(printer_tests PRIVATE ${COUNTERSHADE_TEST_OPTIONS})
target_link_libraries(printer_tests PRIVATE countershade::printer test_support GTest::gtest_main)
gtest_discover_tests(printer_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS printer)

find_program(UMOCKDEV_WRAPPER umockdev-wrapper REQUIRED)
pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
add_executable(printer_usb_tests
  backends/mock_usb_printer.cpp
  backends/usb_backend_test.cpp)
target_compile_options(printer_usb_tests PRIVATE ${COUNTERSHADE_TEST_OPTIONS})
target_link_libraries(printer_usb_tests PRIVATE
  countershade::printer test_support GTest::gtest_main PkgConfig::UMOCKDEV PkgConfig::LIBUSB)
# umockdev-wrapper preloads libumockdev-preload.so, which redirects /sys and /dev into the
# testbed and forwards the usbdevfs ioctls to the mock's handler.
set_target_properties(printer_usb_tests PROPERTIES CROSSCOMPILING_EMULATOR ${UMOCKDEV_WRAPPER})
gtest_discover_tests(printer_usb_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 LABELS printer RUN_SERIAL TRUE)
