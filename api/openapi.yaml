openapi: 3.1.0
info:
  title: countershade job service
  version: 1.0.0
  description: |
    Counter-shading of scanned meshes for colour powder printers (ZCorp Z450), as a job
    service. Upload a mesh, follow the job (poll or Server-Sent Events), download the
    counter-shaded VRML or PLY and the report. Units are in the names: *_bytes, *_mm,
    *_seconds; progress is a fraction in [0, 1]; timestamps are RFC 3339 UTC.

    Authentication: when the server has API tokens configured (always when it listens on a
    non-loopback address), every route but /healthz and /api/v1/openapi.yaml needs
    `Authorization: Bearer TOKEN` or `X-Api-Key: TOKEN`.
servers:
  - url: http://127.0.0.1:8080
security:
  - bearer: []
  - apiKey: []
paths:
  /:
    get:
      summary: The lab's web page (HTML)
      description: |
        The page and its assets (/app.js, /api.js, /results.js, /style.css) are static files
        from the server's www_dir, sent with Cache-Control no-cache and an ETag (304 on
        If-None-Match). They need no token; the page asks for one when the API answers 401.
      security: []
      responses:
        "200":
          description: The page.
          content:
            text/html:
              schema: {type: string}
        "304": {description: Not modified.}
        "404": {$ref: "#/components/responses/NotFound"}
  /app.js:
    get:
      summary: An asset of the web page
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/javascript:
              schema: {type: string}
        "304": {description: Not modified.}
        "404": {$ref: "#/components/responses/NotFound"}
  /api.js:
    get:
      summary: An asset of the web page
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/javascript:
              schema: {type: string}
        "304": {description: Not modified.}
        "404": {$ref: "#/components/responses/NotFound"}
  /results.js:
    get:
      summary: An asset of the web page
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/javascript:
              schema: {type: string}
        "304": {description: Not modified.}
        "404": {$ref: "#/components/responses/NotFound"}
  /style.css:
    get:
      summary: An asset of the web page
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/css:
              schema: {type: string}
        "304": {description: Not modified.}
        "404": {$ref: "#/components/responses/NotFound"}
  /healthz:
    get:
      summary: Liveness
      security: []
      responses:
        "200":
          description: The server is up.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {type: string, const: ok}
  /metrics:
    get:
      summary: Prometheus metrics
      description: |
        Text format 0.0.4: countershade_jobs{state}, countershade_queue_depth,
        countershade_jobs_running, countershade_queue_seconds (summary),
        countershade_stage_seconds{stage} (summary), countershade_ao_rays_per_second,
        countershade_upload_bytes_total, countershade_http_responses_total{status},
        countershade_event_streams.
      responses:
        "200":
          description: Metrics.
          content:
            text/plain:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /api/v1/openapi.yaml:
    get:
      summary: This document
      security: []
      responses:
        "200":
          description: The OpenAPI document.
          content:
            application/yaml:
              schema: {type: string}
  /api/v1/jobs:
    post:
      summary: Upload a mesh and queue a job
      description: |
        The body streams to disk; the format is recognised (PLY, OBJ, OFF, STL, DRC) and the
        header parsed before the answer. 201 means the upload is fsynced and the job
        committed: it is never lost. Over-limit uploads are answered 413 from the headers,
        before any body byte is read (send `Expect: 100-continue` to save the bandwidth).
      parameters:
        - name: filename
          in: query
          description: Name of a raw upload (else Content-Disposition's filename).
          schema: {type: string}
        - name: params
          in: query
          description: Job parameters as JSON (see Params), for a raw upload.
          schema: {type: string}
        - name: sha256
          in: query
          description: Expected SHA-256 of the file (64 lower-case hex digits), checked after the upload.
          schema: {type: string, pattern: "^[0-9a-f]{64}$"}
        - name: X-Countershade-Params
          in: header
          description: Job parameters as JSON, for a raw upload.
          schema: {type: string}
      requestBody:
        required: true
        content:
          application/octet-stream:
            schema: {type: string, format: binary}
          multipart/form-data:
            schema:
              type: object
              required: [file]
              properties:
                file: {type: string, format: binary}
                params: {$ref: "#/components/schemas/Params"}
                sha256: {type: string, pattern: "^[0-9a-f]{64}$"}
      responses:
        "201":
          description: Accepted and queued.
          headers:
            Location:
              description: /api/v1/jobs/{id}
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "411": {$ref: "#/components/responses/Error"}
        "413": {$ref: "#/components/responses/Error"}
        "415": {$ref: "#/components/responses/Error"}
        "422": {$ref: "#/components/responses/Error"}
        "503": {$ref: "#/components/responses/QueueFull"}
        "507": {$ref: "#/components/responses/Error"}
    get:
      summary: List jobs, newest first
      parameters:
        - name: state
          in: query
          schema: {$ref: "#/components/schemas/JobState"}
        - name: cursor
          in: query
          description: next_cursor of the previous page.
          schema: {type: string}
        - name: limit
          in: query
          schema: {type: integer, minimum: 1, maximum: 200, default: 50}
      responses:
        "200":
          description: A page of jobs.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/JobList"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /api/v1/jobs/{id}:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: A job's state, progress, queue position, params as applied, report and error
      responses:
        "200":
          description: The job.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
    delete:
      summary: Cancel a job
      description: |
        A queued job is canceled at once (200). A running job is asked to stop (202, with
        cancel_requested true); it stops within a second and ends canceled.
      responses:
        "200":
          description: Canceled.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "202":
          description: Stopping.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/events:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: Server-Sent Events of a job
      description: |
        `event: state` (id "N", stored, replayed after Last-Event-ID) and `event: progress`
        (id "N.k", live only); data is a JobEvent. The stream ends after the terminal state.
        Lines starting with ':' are keep-alive comments.
      parameters:
        - name: Last-Event-ID
          in: header
          schema: {type: string}
      responses:
        "200":
          description: The event stream.
          content:
            text/event-stream:
              schema: {$ref: "#/components/schemas/JobEvent"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
  /api/v1/jobs/{id}/result.wrl:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The counter-shaded part as VRML 2.0, in mm, with per-vertex colours
      responses:
        "200":
          description: VRML.
          content:
            model/vrml:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/result.ply:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The counter-shaded part as PLY, in mm, with per-vertex colours
      responses:
        "200":
          description: PLY.
          content:
            application/octet-stream:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/report.json:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The engine's report (params, counts, estimates, AO statistics, seconds per stage)
      responses:
        "200":
          description: The report.
          content:
            application/json:
              schema: {type: object}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
components:
  securitySchemes:
    bearer: {type: http, scheme: bearer}
    apiKey: {type: apiKey, in: header, name: X-Api-Key}
  parameters:
    JobId:
      name: id
      in: path
      required: true
      schema: {type: string, pattern: "^[0-9a-f]{32}$"}
  responses:
    Error:
      description: An error.
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    BadRequest:
      description: A parameter is wrong; error.field names it (e.g. "rays", "lighting.spread_deg").
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Unauthorized:
      description: Missing or wrong token.
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    NotFound:
      description: No such job.
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Conflict:
      description: The job is in the wrong state for this (e.g. canceling a finished job).
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    QueueFull:
      description: The bounded queue is full.
      headers:
        Retry-After:
          description: Seconds.
          schema: {type: integer}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
  schemas:
    Error:
      type: object
      required: [error]
      properties:
        error:
          type: object
          required: [code, message]
          properties:
            code:
              type: string
              description: |
                bad_params, bad_multipart, missing_file, unknown_field, bad_sha256, bad_state,
                bad_limit, bad_cursor, bad_last_event_id, unauthorized, not_found,
                method_not_allowed, wrong_state, length_required, upload_too_large,
                body_too_large, header_too_large, unsupported_media_type, unsupported_format,
                unreadable_mesh, checksum_mismatch, empty_upload, queue_full, io_error, internal
            message: {type: string}
            field: {type: string}
    JobState:
      type: string
      enum: [queued, running, succeeded, failed, canceled]
    JobError:
      type: [object, "null"]
      required: [code, message]
      properties:
        code:
          type: string
          description: unreadable_mesh, bad_params, does_not_fit, io_error, solver_failed, out_of_memory, internal
        message: {type: string}
    Job:
      type: object
      required: [id, state, stage, progress, filename, format, size_bytes, sha256, params,
                 report, error, cancel_requested, attempts, created_at]
      properties:
        id: {type: string, pattern: "^[0-9a-f]{32}$"}
        state: {$ref: "#/components/schemas/JobState"}
        stage:
          type: string
          description: read, prepare, size, ambient_occlusion, scattering, shading, write; "" unless running
        progress: {type: number, minimum: 0, maximum: 1, description: of the current stage}
        queue_position: {type: [integer, "null"], description: 0 = next; only while queued}
        filename: {type: string}
        format: {type: string, enum: [ply, obj, off, stl, drc]}
        size_bytes: {type: integer}
        vertex_count: {type: [integer, "null"]}
        face_count: {type: [integer, "null"]}
        sha256: {type: string}
        params: {$ref: "#/components/schemas/Params"}
        report: {type: [object, "null"], description: the engine's report once succeeded}
        error: {$ref: "#/components/schemas/JobError"}
        cancel_requested: {type: boolean}
        attempts: {type: integer, description: runs started; a restart mid-run counts again}
        created_at: {type: string, format: date-time}
        started_at: {type: [string, "null"], format: date-time}
        finished_at: {type: [string, "null"], format: date-time}
    JobList:
      type: object
      required: [jobs, next_cursor]
      properties:
        jobs:
          type: array
          items: {$ref: "#/components/schemas/Job"}
        next_cursor: {type: [string, "null"]}
    JobEvent:
      type: object
      required: [id, type, job_id, state, stage, progress, at]
      properties:
        id: {type: string, description: '"N" (state) or "N.k" (progress)'}
        type: {type: string, enum: [state, progress]}
        job_id: {type: string}
        state: {$ref: "#/components/schemas/JobState"}
        stage: {type: string}
        progress: {type: number, minimum: 0, maximum: 1}
        error: {$ref: "#/components/schemas/JobError"}
        at: {type: string, format: date-time}
    Params:
      type: object
      description: The engine's parameters; every key optional. Unknown keys are rejected (400).
      additionalProperties: false
      properties:
        height_mm: {type: number, description: final Z height; exclusive with scale and fit}
        scale: {type: number, description: mm per input unit}
        fit: {type: boolean, description: the largest size inside the build volume}
        orient: {type: string, enum: [keep, min-height]}
        rays: {type: integer, minimum: 16, maximum: 65536, default: 256}
        lighting:
          type: object
          properties:
            model: {type: string, enum: [uniform, top, directional]}
            direction: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
            spread_deg: {type: number}
        scattering:
          type: object
          properties:
            model: {type: string, enum: [heat, laplacian]}
            radius_mm: {type: number}
            iterations: {type: integer}
        strength: {type: number, minimum: 0, maximum: 10, default: 1}
        base_color:
          oneOf:
            - {type: array, items: {type: number, minimum: 0, maximum: 1}, minItems: 3, maxItems: 3}
            - {type: string, const: scan}
        layer_mm: {type: number, enum: [0.102, 0.089]}
        seed: {type: integer}
