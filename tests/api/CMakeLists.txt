# The REST contract is valid OpenAPI: api/openapi.yaml linted by @redocly/cli from npm. (That the
# router serves exactly the document's routes is checked in tests/server/http.)
add_test(NAME openapi_lint
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${CMAKE_CURRENT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/node ${PROJECT_SOURCE_DIR}/api/openapi.yaml)
set_tests_properties(openapi_lint PROPERTIES LABELS api TIMEOUT 300 SKIP_RETURN_CODE 77)
