# Deployment files (deploy/): the systemd unit checked with systemd's own tools after a real
# `cmake --install` of this build tree. Skips (exit 77) where systemd-analyze is absent or
# cannot run.
add_test(NAME deploy.systemd_unit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(deploy.systemd_unit PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS deploy)

# Operations: the log's one line per job event, read from the real server's stderr after jobs
# that succeed (and are auto-printed to a hot folder), fail and are canceled over HTTP.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME deploy.job_log
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/job_log_test.py $<TARGET_FILE:countershade-server>)
set_tests_properties(deploy.job_log PROPERTIES TIMEOUT 180 LABELS deploy)

# The README's backup (while the server runs) and restore (into a new data dir, then a server
# on it), with deploy/backup.sh and deploy/restore.sh. Skips (77) without the sqlite3 command.
add_test(NAME deploy.backup_restore
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/backup_restore_test.py ${PROJECT_SOURCE_DIR}
          $<TARGET_FILE:countershade-server>)
set_tests_properties(deploy.backup_restore PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS deploy)
