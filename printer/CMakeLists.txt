# The printer spooler: printer configuration, a durable SQLite spool, and the hot-folder and
# USB (printer class 7, libusb-1.0) backends. Also home of the SQLite wrapper the job store
# reuses.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET GLOBAL sqlite3)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET GLOBAL libusb-1.0)

add_library(printer STATIC
  backend.cpp
  device_id.cpp
  job_ticket.cpp
  hotfolder_backend.cpp
  printer_config.cpp
  spooler.cpp
  sqlite_database.cpp
  usb_backend.cpp)
add_library(countershade::printer ALIAS printer)
target_include_directories(printer PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(printer PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(printer
  PUBLIC countershade::engine nlohmann_json::nlohmann_json PkgConfig::SQLITE3 Threads::Threads
  PRIVATE PkgConfig::LIBUSB)
