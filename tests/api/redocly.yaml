# Redocly's recommended rules, with what generated clients need made errors: every operation
# named, each name once. Two warnings are off on purpose: the service is the lab's own (no
# license to declare), and /healthz and /api/v1/openapi.yaml have no 4xx answer to describe.
extends:
  - recommended
rules:
  operation-operationId: error
  operation-operationId-unique: error
  operation-operationId-url-safe: error
  info-license: off
  operation-4xx-response: off
