# Deployment files (deploy/): the systemd unit checked with systemd's own tools after a real
# `cmake --install` of this build tree. Skips (exit 77) where systemd-analyze is absent or
# cannot run.
add_test(NAME deploy.systemd_unit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(deploy.systemd_unit PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS deploy)
