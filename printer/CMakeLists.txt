# The printer spooler: printer configuration, backends (hot folder; USB printer class 7 with
# libusb-1.0; IEEE 1284 device IDs) and the durable SQLite spool with its job tickets.
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET GLOBAL libusb-1.0)

add_library(printer STATIC
  printer_config.cpp
  backends/backend.cpp
  backends/device_id.cpp
  backends/hotfolder_backend.cpp
  backends/usb_backend.cpp
  spool/job_ticket.cpp
  spool/spool_entry.cpp
  spool/sqlite_spool_store.cpp
  spool/spooler.cpp)
add_library(countershade::printer ALIAS printer)
target_compile_options(printer PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(printer
  PUBLIC countershade::engine nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PkgConfig::LIBUSB)
