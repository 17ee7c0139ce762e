# The web page in a real browser (Debian chromium + playwright-core from npm) against the real
# server. Screenshots of the main states land in tests/web/screenshots/ of the build dir.
add_test(NAME web_page
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/node)
set_tests_properties(web_page PROPERTIES
  LABELS web
  COST 60  # its seconds under ctest -j2: started first, not last (tests/server/CMakeLists.txt)
  TIMEOUT 300
  SKIP_RETURN_CODE 77
  ENVIRONMENT "COUNTERSHADE_SERVER=$<TARGET_FILE:countershade-server>;COUNTERSHADE_SHARED_MESHES=${COUNTERSHADE_SHARED_MESHES};COUNTERSHADE_SCREENSHOTS=${CMAKE_CURRENT_BINARY_DIR}/screenshots")
