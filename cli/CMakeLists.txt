# The `countershade` command line: a front end over the engine and the printer spooler.
add_executable(countershade
  arguments.cpp
  calibrate_command.cpp
  cli_run.cpp
  enhance_command.cpp
  info_command.cpp
  main.cpp
  pack_command.cpp
  params_flags.cpp
  preview_command.cpp
  printer_commands.cpp
  progress_display.cpp
  signal_cancellation.cpp)
target_compile_options(countershade PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(countershade PRIVATE countershade::engine countershade::printer)

include(GNUInstallDirs)
install(TARGETS countershade RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
