openapi: 3.1.0
info:
  title: countershade job service
  version: 1.0.0
  description: |
    Counter-shading of scanned meshes for colour printers (the ZCorp Z450 and the printer
    profiles of GET /api/v1/printer-models), as a job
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
      operationId: getPage
      summary: The lab's web page (HTML)
      description: |
        The page and its assets (/app.js, /api.js, /results.js, /builds.js, /style.css) are static files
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
      operationId: getAppScript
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
      operationId: getApiScript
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
      operationId: getResultsScript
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
  /builds.js:
    get:
      operationId: getBuildsScript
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
      operationId: getStyleSheet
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
      operationId: getHealth
      summary: Liveness, and the job store's reachability
      security: []
      responses:
        "200":
          description: The server is up and reaches its job store.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {type: string, const: ok}
        "503":
          description: |
            The job store (a PostgreSQL database shared by nodes) cannot be reached; the
            reason is PostgreSQL's message. The SQLite store is always reachable.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {type: string, const: unavailable}
                  store: {type: string, const: unreachable}
                  reason: {type: string}
  /metrics:
    get:
      operationId: getMetrics
      summary: Prometheus metrics
      description: |
        Text format 0.0.4: countershade_jobs{state}, countershade_queue_depth,
        countershade_jobs_running, countershade_queue_seconds (summary),
        countershade_stage_seconds{stage} (summary), countershade_ao_rays_per_second,
        countershade_upload_bytes_total, countershade_http_responses_total{status},
        countershade_event_streams; with a PostgreSQL store shared by nodes, per node,
        countershade_store_claims_total, countershade_store_lease_renewals_total and
        countershade_store_lease_expiries_total, and countershade_queue_depth is the store's
        queued jobs.
      responses:
        "200":
          description: Metrics.
          content:
            text/plain:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /api/v1/openapi.yaml:
    get:
      operationId: getOpenApiDocument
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
      operationId: createJob
      summary: Upload a mesh (or a textured scan's files, or a ZIP of them) and queue a job
      description: |
        The body streams to disk; the format is recognised (PLY, OBJ, OFF, STL, DRC, WRL, glTF
        .gltf and .glb) and the header parsed before the answer. 201 means the upload is
        fsynced and the job committed: it is never lost. Over-limit uploads are answered 413
        from the headers, before any body byte is read (send `Expect: 100-continue` to save the
        bandwidth), and so are uploads whose Content-Length would leave less free disk than the
        server's reserve (507, error code insufficient_storage).

        A textured scan comes with the files its mesh names (an OBJ's MTL and images, a glTF's
        .bin and images): as several `file` parts of one multipart body, each under its own
        (sanitised) name, or as one ZIP (a raw body of type application/zip, or any body or
        file part starting with PK\3\4 or named .zip), whose folders are kept. The main file
        is the one mesh among them (by extension: .obj .gltf .glb .ply .stl .off .drc .wrl),
        or the one the `main` field names; none is 422 no_mesh, several without `main` 422
        several_meshes, a `main` that names no file 400 unknown_main, two parts of the same
        name 400 duplicate_file, more parts than upload_file_limit 413 too_many_files. A ZIP
        is checked entry by entry before anything is unpacked, and a refused one leaves no job
        and no file: 400 zip_malformed, zip_path_traversal (".."), zip_absolute_path ("/",
        "C:"), zip_bad_name (backslashes, control characters, empty or "." components, a
        folder with data), zip_duplicate_name, zip_symlink, zip_special_file, zip_size_mismatch
        (an entry that inflates to more or less than it declares; inflating stops one byte
        past it); 413 zip_too_large (over zip_unpacked_limit_bytes); 422 zip_too_many_entries
        (zip_entry_limit), zip_encrypted, zip_unsupported_method, zip_ratio (an entry over
        1 MiB inflating more than zip_ratio_limit times). Each names the entry, and `field`
        is file (main for the choice of the main file). The job's filename is the main file's
        name (several files) or the ZIP's, its size_bytes all files' bytes (or the ZIP's).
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
          description: |
            Expected SHA-256 of the file (64 lower-case hex digits), checked after the upload:
            of several files, the main one's; of a ZIP, the ZIP's own bytes.
          schema: {type: string, pattern: "^[0-9a-f]{64}$"}
        - name: main
          in: query
          description: |
            Of a ZIP upload, the main file: its path inside the ZIP, or a base name only one
            entry has. Needed when it holds several meshes.
          schema: {type: string}
        - name: X-Countershade-Params
          in: header
          description: Job parameters as JSON, for a raw upload.
          schema: {type: string}
      requestBody:
        required: true
        content:
          application/octet-stream:
            schema: {type: string, format: binary}
          application/zip:
            schema: {type: string, format: binary}
          multipart/form-data:
            schema:
              type: object
              required: [file]
              properties:
                file:
                  description: One part per file (up to upload_file_limit), or one ZIP.
                  type: array
                  items: {type: string, format: binary}
                params: {$ref: "#/components/schemas/Params"}
                sha256:
                  description: Of the main file (of a ZIP, of the ZIP).
                  type: string
                  pattern: "^[0-9a-f]{64}$"
                main:
                  description: The main file's name (of a ZIP, its path inside it).
                  type: string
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
      operationId: listJobs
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
      operationId: getJob
      summary: A job's state, progress, queue position, params as applied, report and error
      responses:
        "200":
          description: The job.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
    delete:
      operationId: deleteJob
      summary: Cancel a job, or remove a finished one
      description: |
        A queued job is canceled at once (200). A running job is asked to stop (202, with
        cancel_requested true); it stops within a second and ends canceled. A finished job
        (succeeded, failed, canceled) is removed, its files and its row (204); from then on
        every route of the job answers 410. A succeeded job still waiting to print (a spool
        entry not final, or an auto-print waiting to be retried) is 409: cancel its spool entry
        first. To cancel without ever removing a result, use POST /api/v1/jobs/{id}/cancel.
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
        "204": {description: Removed.}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/cancel:
    parameters:
      - $ref: "#/components/parameters/JobId"
    post:
      operationId: cancelJob
      summary: Cancel a queued or running job; never removes anything
      description: |
        A queued job is canceled at once (200). A running job is asked to stop (202, with
        cancel_requested true); it stops within a second and ends canceled. A job that has
        already finished (succeeded, failed, canceled) is 409 already_finished and stays as it
        is, so a cancel that races the job's end cannot remove its result (DELETE would).
        No request body.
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
        "410": {$ref: "#/components/responses/Gone"}
        "409":
          description: The job has already finished (already_finished); nothing was changed.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
  /api/v1/jobs/{id}/events:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobEvents
      summary: Server-Sent Events of a job
      description: |
        `event: state` (id "N", stored, replayed after Last-Event-ID) and `event: progress`
        (id "N.k", live only); data is a JobEvent. The stream ends after the terminal state, or
        when the server stops after an `event: stopping` (no id; `retry: 5000`, so EventSource
        reconnects with Last-Event-ID and resumes once the server is back).
        A job that succeeded with a print request ("print" in its params) that is not spooled
        yet keeps its stream open past "succeeded": `event: auto_print` (id "N.k", live only)
        carries auto_print_retry each time the spool could not take the print (attempts, last
        error, next attempt), and a last one with auto_print_retry null once it is spooled;
        the stream ends after that one. A client connecting while the print waits gets the
        current wait at once.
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
        "410": {$ref: "#/components/responses/Gone"}
  /api/v1/jobs/{id}/result.wrl:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobResultWrl
      summary: The counter-shaded part as VRML 2.0, in mm, with per-vertex colours
      responses:
        "200":
          description: VRML.
          content:
            model/vrml:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/result.ply:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobResultPly
      summary: The counter-shaded part as PLY, in mm, with per-vertex colours
      responses:
        "200":
          description: PLY.
          content:
            application/octet-stream:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/result.3mf:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobResultThreeMf
      summary: The counter-shaded part as 3MF, in mm, coloured per triangle corner
      description: |
        One object and one build item. Colours are the Materials and Properties extension's
        (a m:colorgroup, and pid with p1, p2, p3 on each triangle: each corner its vertex's
        colour); a textured result carries its counter-shaded images as texture2d resources
        inside the package, mapped with a texture2dgroup. For current colour printers (HP Jet
        Fusion, Stratasys J-series through GrabCAD Print, ProJet CJP). A job that ran before
        3MF output existed has none (404).
      responses:
        "200":
          description: 3MF (a ZIP package).
          content:
            model/3mf:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/result.obj:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobResultObj
      summary: The counter-shaded part as OBJ, in mm, with per-vertex colours (v x y z r g b)
      description: |
        Colours as floats in [0, 1] after each vertex's position, the extension most viewers
        and slicers read; a textured result's colours are baked from its counter-shaded
        images. A job that ran before OBJ output existed has none (404).
      responses:
        "200":
          description: OBJ.
          content:
            model/obj:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/result.zip:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobResultZip
      summary: A textured result as ZPrint takes it, result.wrl with its PNG(s) in one ZIP
      description: |
        The VRML's ImageTextures name the PNGs beside it at the archive's root (result.png, or
        result_1.png, result_2.png, ... for several images). Written with the job's other
        results, so it is complete once the job has succeeded. A job whose result has no
        texture (a mesh with vertex colours, or a flat base_color) has none: 404 no_texture.
      responses:
        "200":
          description: ZIP.
          content:
            application/zip:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/result.png:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobResultPng
      summary: The counter-shaded texture of a textured result, the PNG result.wrl names
      description: |
        404 no_texture for a result without a texture; 404 several_textures when the texture
        is several images (download result.zip, which holds them all).
      responses:
        "200":
          description: PNG.
          content:
            image/png:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/preview.png:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobPreview
      summary: A picture of the print before it is printed (PNG, with a 1 cm scale bar)
      description: |
        Rendered by the engine from the finished job (Embree primary rays, orthographic, the
        appearance baked per vertex): plain = the uniform-colour print, scattering included;
        enhanced = the counter-shaded print; opaque = the ideal shading, no scattering;
        color = the colour map alone, unlit. A textured job's previews are rendered from its
        texture per pixel: plain and opaque show the scan's own texture, enhanced and color
        the counter-shaded one. Cached in the job's folder after the first
        render, which runs off the I/O threads (a second or more; concurrent first requests
        share one render). plain and enhanced, front, 512 are rendered when the job runs.
      parameters:
        - {name: kind, in: query, schema: {type: string, enum: [plain, enhanced, opaque, color], default: enhanced}}
        - {name: view, in: query, schema: {type: string, enum: [front, back, left, right, top], default: front}}
        - {name: size, in: query, description: Image side in pixels (square)., schema: {type: integer, minimum: 64, maximum: 2048, default: 512}}
      responses:
        "200":
          description: The PNG (8-bit RGB, size x size).
          content:
            image/png:
              schema: {type: string, format: binary}
        "400":
          description: A query field is wrong (bad_kind, bad_view, bad_size); error.field names it.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404":
          description: No such job, or it has no preview inputs that can be read (no_preview; it ran before previews existed, or a file of them is missing or cut, named in the message).
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "409": {$ref: "#/components/responses/Conflict"}
        "503":
          description: The server is stopping.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
  /api/v1/jobs/{id}/report.json:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobReport
      summary: The engine's report (params, counts, estimates, AO statistics, seconds per stage)
      responses:
        "200":
          description: The report.
          content:
            application/json:
              schema: {type: object}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/jobs/{id}/print:
    parameters:
      - $ref: "#/components/parameters/JobId"
    post:
      operationId: printJob
      summary: Send a succeeded job's VRML to a printer (queue a spool entry)
      description: |
        The entry is committed before the answer and sent by the spooler: one print at a time
        per printer, in submission order; an offline or busy printer is retried with backoff.
        The hot-folder backend writes "<job>.<entry>.wrl" and its ticket "<job>.<entry>.json".
        An unfinished (pending or sending) entry of the same job on the same printer is not
        doubled: the answer is 409 with that entry in `spool_entry`.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/PrintRequest"}
      responses:
        "201":
          description: Spooled.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SpoolEntry"}
        "202":
          description: |
            The printer batches (its auto_batch_minutes > 0): the print is stored as waiting
            for the printer's batch and goes out with it, in a build printed as one entry.
          content:
            application/json:
              schema:
                type: object
                required: [job_id, auto_batch]
                properties:
                  job_id: {type: string}
                  auto_batch: {$ref: "#/components/schemas/AutoBatch"}
        "400":
          description: |
            The body is not {"printer": NAME} (bad_params, unknown_field) or no printer has
            that name (unknown_printer); error.field is "printer".
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409":
          description: |
            The job has not succeeded (wrong_state), or it is already spooled to this printer
            and that entry has not finished (already_spooled, with the entry).
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SpoolConflict"}
        "503":
          description: The spool is full (spool_capacity unfinished entries, 1000 by default) or the server is stopping.
          headers:
            Retry-After:
              description: Seconds.
              schema: {type: integer}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
  /api/v1/builds:
    post:
      operationId: createBuild
      summary: Pack succeeded jobs into one build of its printer, planned on the worker pool
      description: |
        The parts are the jobs' result.ply files (placed, in mm, with their colours). Each is
        voxelised and grown by gap_mm (also the least distance to the bed's walls), then placed
        lowest first, turning about Z by quarter turns when rotate is "quarter", every 15
        degrees when it is "free" (24 turns: slower, for parts that nest at a slant); a part only
        goes where nothing is above it, so the parts come out in reverse order, lifted straight
        up. 201 means the build is committed (never lost) and queued; follow it with GET
        /api/v1/builds/{id} or its events.

        The build is for its printer's profile (the request's printer, else the first configured
        printer; z450 without printers): its bed, height limit, default layer and estimates.

        One build is one print: when the parts need more than one build, the build holds
        what fits in the first, `left_over_jobs` lists the jobs left out and `builds_needed`
        says how many builds all of them need, for the client to plan another build of the
        left-over jobs.

        A part is refused (422 part_too_large) when its bounding box, with gap_mm to every wall,
        fits the printer's volume (203 x 254 x 204 mm on the z450) in no allowed turn. The packer rounds up to whole
        voxels (1 mm), so a part within a millimetre of the limit may pass this and fail the
        build with error code does_not_fit.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/BuildRequest"}
      responses:
        "201":
          description: Committed and queued.
          headers:
            Location:
              description: The build's URL.
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Build"}
        "400":
          description: |
            error.field names what is wrong: "body" (not a JSON object), an unknown member
            (unknown_field), "jobs" (missing, not an array, empty), "jobs[i]" (not a string, or
            listed twice), "gap_mm" (not a number from 0 to 20), "rotate" (not quarter, none or free),
            "printer" (not a string; unknown_printer for a name no printer has).
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404":
          description: A job id names no job (not_found); error.field is "jobs[i]".
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "409":
          description: A job has not succeeded (wrong_state); error.field is "jobs[i]".
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "410":
          description: A job was removed (gone); error.field is "jobs[i]".
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "422":
          description: A part is larger than the build volume (part_too_large); error.field is "jobs[i]".
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "503": {$ref: "#/components/responses/QueueFull"}
    get:
      operationId: listBuilds
      summary: Builds, newest first
      parameters:
        - name: limit
          in: query
          schema: {type: integer, minimum: 1, maximum: 200, default: 50}
      responses:
        "200":
          description: The builds.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/BuildList"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /api/v1/builds/{id}:
    parameters:
      - $ref: "#/components/parameters/BuildId"
    get:
      operationId: getBuild
      summary: A build's state, progress, request, report once planned, and spool entry
      responses:
        "200":
          description: The build.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Build"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
    delete:
      operationId: deleteBuild
      summary: Cancel a build, or remove a finished one
      description: |
        A queued build is canceled at once (200). A running one is asked to stop (202, with
        cancel_requested true) and ends canceled. A finished build is removed with its files
        (204); from then on its routes answer 404. A build whose print is still in the spool
        (pending or sending) is 409: cancel its spool entry first.
      responses:
        "200":
          description: Canceled.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Build"}
        "202":
          description: Stopping.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Build"}
        "204": {description: Removed.}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/builds/{id}/events:
    parameters:
      - $ref: "#/components/parameters/BuildId"
    get:
      operationId: getBuildEvents
      summary: Server-Sent Events of a build
      description: |
        As a job's events (GET /api/v1/jobs/{id}/events): `event: state` (id "N", stored,
        replayed after Last-Event-ID) and `event: progress` (id "N.k", live only; stages read,
        packing, write), `event: stopping` when the server stops. data is a JobEvent whose
        job_id is the build's id. The stream ends after the terminal state.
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
        "410": {$ref: "#/components/responses/Gone"}
  /api/v1/builds/{id}/result.wrl:
    parameters:
      - $ref: "#/components/parameters/BuildId"
    get:
      operationId: getBuildResultWrl
      summary: The whole build as one VRML 2.0 file (a Shape per part, placed, in mm, with its colours)
      responses:
        "200":
          description: VRML.
          content:
            model/vrml:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/builds/{id}/report.json:
    parameters:
      - $ref: "#/components/parameters/BuildId"
    get:
      operationId: getBuildReport
      summary: The build's report (the Build's report member)
      responses:
        "200":
          description: The report.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/BuildReport"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/builds/{id}/preview.png:
    parameters:
      - $ref: "#/components/parameters/BuildId"
    get:
      operationId: getBuildPreview
      summary: A picture of the build from above or from the front, the parts in their colours
      parameters:
        - {name: view, in: query, schema: {type: string, enum: [top, front], default: top}}
      responses:
        "200":
          description: PNG, 768 x 768.
          content:
            image/png:
              schema: {type: string, format: binary}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409": {$ref: "#/components/responses/Conflict"}
  /api/v1/builds/{id}/print:
    parameters:
      - $ref: "#/components/parameters/BuildId"
    post:
      operationId: printBuild
      summary: Send a succeeded build to a printer as one spool entry
      description: |
        One spool entry for the whole build: its job_id is the build's id, its print file the
        build's VRML, its ticket lists the parts' job ids (parts). The printer is the body's,
        else the one the build was planned for. An unfinished entry of the same build on the
        same printer is not doubled: the answer is 409 with that entry in `spool_entry`.
      requestBody:
        required: false
        content:
          application/json:
            schema: {$ref: "#/components/schemas/PrintRequest"}
      responses:
        "201":
          description: Spooled.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SpoolEntry"}
        "400":
          description: |
            The body is not {"printer": NAME} (bad_params, unknown_field), neither it nor the
            build names a printer (bad_params), or no printer has that name (unknown_printer);
            error.field is "printer".
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "410": {$ref: "#/components/responses/Gone"}
        "409":
          description: |
            The build has not succeeded (wrong_state), or it is already spooled to this printer
            and that entry has not finished (already_spooled, with the entry).
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SpoolConflict"}
        "503":
          description: The spool is full or the server is stopping.
          headers:
            Retry-After:
              description: Seconds.
              schema: {type: integer}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
  /api/v1/printers:
    get:
      operationId: listPrinters
      summary: The configured printers with their state and queue length
      responses:
        "200":
          description: The printers, in configuration order.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/PrinterList"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /api/v1/printer-models:
    get:
      operationId: listPrinterModels
      summary: The printer profiles the server knows, for the page's limits
      responses:
        "200":
          description: The built-in profiles, then the config's own, and the default's name.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/PrinterModelList"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /api/v1/spool:
    get:
      operationId: listSpoolEntries
      summary: Spool entries, newest first
      parameters:
        - name: printer
          in: query
          description: Only this printer's entries.
          schema: {type: string, pattern: "^[A-Za-z0-9._-]{1,64}$"}
        - name: state
          in: query
          schema: {$ref: "#/components/schemas/SpoolState"}
        - name: job_id
          in: query
          description: Only this job's entries.
          schema: {type: string, pattern: "^[0-9a-f]{32}$"}
        - name: limit
          in: query
          schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
      responses:
        "200":
          description: The entries.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SpoolEntryList"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /api/v1/spool/{id}:
    parameters:
      - $ref: "#/components/parameters/SpoolId"
    get:
      operationId: getSpoolEntry
      summary: One spool entry
      responses:
        "200":
          description: The entry.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SpoolEntry"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
    delete:
      operationId: cancelSpoolEntry
      summary: Cancel a spool entry
      description: |
        A pending entry is canceled at once (200). A sending one is asked to stop at the
        backend's next safe point (202, cancel_requested true); it ends canceled, or completed
        if the print had already reached the printer. A finished entry is 409.
      responses:
        "200":
          description: Canceled.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SpoolEntry"}
        "202":
          description: Stopping.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SpoolEntry"}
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
    BuildId:
      name: id
      in: path
      required: true
      schema: {type: string, pattern: "^[0-9a-f]{32}$"}
    SpoolId:
      name: id
      in: path
      required: true
      description: A spool entry id (decimal, from 1).
      schema: {type: integer, minimum: 1}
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
      description: No such job (or build).
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Gone:
      description: |
        The job or build was removed: by DELETE, or (jobs) by the server's retention
        (retention_days, retention_budget_bytes); the message says which.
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
                unreadable_mesh, checksum_mismatch, empty_upload, queue_full, io_error, internal,
                unknown_printer, already_spooled, spool_unavailable, gone, insufficient_storage,
                already_finished, part_too_large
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
          description: |
            unreadable_mesh, invalid_mesh (read, but every face degenerate or no vertex left),
            bad_params, does_not_fit, io_error, solver_failed, out_of_memory, canceled,
            internal (a bug of ours, never bad input)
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
          description: read, prepare, size, ambient_occlusion, scattering, shading, texture (a textured scan), write; "" unless running
        progress: {type: number, minimum: 0, maximum: 1, description: of the current stage}
        queue_position: {type: [integer, "null"], description: 0 = next; only while queued}
        filename: {type: string}
        format:
          type: string
          enum: [ply, obj, off, stl, drc, wrl, gltf, glb]
          description: the main file's, when several files or a ZIP were uploaded
        size_bytes: {type: integer, description: "the upload's bytes: every file's, or the ZIP's"}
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
        spool_entry: {$ref: "#/components/schemas/JobSpoolEntry"}
        auto_print_retry: {$ref: "#/components/schemas/AutoPrintRetry"}
        auto_batch: {$ref: "#/components/schemas/AutoBatch"}
        results:
          type: array
          description: |
            A succeeded job's downloads, each a route under /api/v1/jobs/{id}/, in this order:
            result.wrl, result.ply, result.3mf, result.obj, result.zip and result.png (a
            textured result only), report.json. Absent until the job has succeeded.
          items:
            type: string
            enum: [result.wrl, result.ply, result.3mf, result.obj, result.zip, result.png,
                   report.json]
    AutoBatch:
      type: [object, "null"]
      description: |
        The job's newest print to a printer with auto-batching on (auto_batch_minutes > 0),
        by hand or its auto-print. It waits until due_at (the printer's oldest waiting print's
        start plus the window), is then planned into a build with the printer's other waiting
        prints (build_id), and that build is spooled once as one entry (spool_entry_id, whose
        job_id is the build's). Null when the job was never printed to a batching printer.
      required: [printer, waiting_since, due_at, build_id, spool_entry_id]
      properties:
        printer: {type: string}
        waiting_since: {type: string, format: date-time}
        due_at: {type: string, format: date-time, description: "not planned before this (UTC)"}
        build_id: {type: [string, "null"], description: "its batch's build, once planned"}
        spool_entry_id: {type: [integer, "null"], description: "that build's spool entry, once spooled"}
    AutoPrintRetry:
      type: [object, "null"]
      description: |
        The job's auto-print ("print" in its params) could not be spooled when the job
        succeeded (the spool is full, the printer is no longer configured, the spooler
        refuses) and waits to be tried again, after a backoff that starts at
        auto_print_retry_initial_seconds (5) and doubles up to auto_print_retry_max_seconds
        (600). Null when nothing waits; it clears once the print is spooled (spool_entry then
        shows the entry). While it waits the job is waiting to print: retention keeps it and
        DELETE answers 409.
      required: [printer, attempts, last_error, next_attempt_at]
      properties:
        printer: {type: string}
        attempts: {type: integer, minimum: 1, description: failed attempts so far}
        last_error: {type: string, description: "why the last attempt failed; no server path"}
        next_attempt_at: {type: string, format: date-time, description: "not tried again before this (UTC)"}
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
        id: {type: string, description: '"N" (state) or "N.k" (progress, auto_print)'}
        type: {type: string, enum: [state, progress, auto_print]}
        job_id: {type: string}
        state: {$ref: "#/components/schemas/JobState"}
        stage: {type: string}
        progress: {type: number, minimum: 0, maximum: 1}
        error: {$ref: "#/components/schemas/JobError"}
        auto_print_retry:
          description: auto_print events only; null once the print is spooled
          $ref: "#/components/schemas/AutoPrintRetry"
        at: {type: string, format: date-time}
    Params:
      type: object
      description: The engine's parameters; every key optional. Unknown keys are rejected (400).
      additionalProperties: false
      properties:
        height_mm: {type: number, description: final Z height; exclusive with scale and fit}
        scale: {type: number, description: mm per input unit}
        fit: {type: boolean, description: the largest size inside the build volume}
        orient: {type: string, enum: [keep, y-up, min-height]}
        rays: {type: integer, minimum: 16, maximum: 65536, default: 256, description: "AO directions per vertex; with sampling.mode adaptive the most a vertex gets"}
        max_ray_mm:
          type: [number, "null"]
          exclusiveMinimum: 0
          maximum: 10000
          default: null
          description: |
            Occluders farther than this along a ray (mm at the printed size) are ignored; null:
            no limit. The colour keeps only the occlusion's fine part (ao - blurred), which
            far-away geometry changes little, and short rays cost less.
        sampling:
          type: object
          additionalProperties: false
          description: |
            fixed (the default): every vertex gets rays. adaptive: first_rays per vertex, then,
            where their estimated standard error is above standard_error, more (in doublings of
            first_rays, up to rays); the report's ambient_occlusion.rays_cast says how many.
          properties:
            mode: {type: string, enum: [fixed, adaptive], default: fixed}
            first_rays: {type: integer, minimum: 16, maximum: 65536, default: 64}
            standard_error: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.01}
        lighting:
          type: object
          properties:
            model: {type: string, enum: [uniform, top, mixed, directional]}
            direction: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
            spread_deg: {type: number}
            top_share: {type: number, minimum: 0, maximum: 1, default: 0.5, description: "mixed: the share of the light from above"}
        scattering:
          type: object
          properties:
            model: {type: string, enum: [heat, laplacian]}
            radius_mm: {type: number}
            iterations: {type: integer}
            thin_light:
              type: boolean
              default: false
              description: |
                Heat model: the print model also adds the light that thin parts (thinner than
                about 12 x radius_mm) pass through from their far side.
        strength: {type: number, minimum: 0, maximum: 10, default: 1}
        amplitude:
          description: |
            What strength 1 means. optimised (the default): per vertex the albedo that brings
            the predicted print (albedo x blurred accessibility) closest to the opaque shading,
            easing back to the base colour where the print is dark. balanced: the same
            without easing (exact wherever no channel clamps). percentile (the paper's
            mapping): d scaled by the 98th percentile of |d|; it over-corrects (see the
            README's method and tests/fidelity).
          type: string
          enum: [optimised, balanced, percentile]
          default: optimised
        occlusion_share:
          description: |
            Optimised amplitude only: the share of the occlusion difference (ao - blurred) the
            colour restores; the convexity glow is corrected in full either way. When absent,
            0.5 under lighting model uniform and 1 under every other light: the fidelity
            benchmark's renders ask for about half under a uniform sky (tests/fidelity).
          type: number
          minimum: 0
          maximum: 1
        glow_gain:
          description: |
            The convexity glow (a scattering material's own brightening of crests) the print is
            predicted to show, as a multiple of the model's fit on corrugated slabs; the
            optimised amplitude corrects it and the report's detail score predicts with it.
            When absent, 1.2 under lighting model uniform (the fidelity benchmark's renders of
            real meshes under a sky ask for it) and 1 under every other light.
          type: number
          minimum: 0
          maximum: 4
        base_color:
          oneOf:
            - {type: array, items: {type: number, minimum: 0, maximum: 1}, minItems: 3, maxItems: 3}
            - {type: string, const: scan}
        printer_model:
          description: |
            The printer profile the part is sized (fit, height_mm, the default height shrunk to
            fit), checked (DoesNotFitError, layer_mm) and estimated for: a built-in or the
            server's own profile by name (GET /api/v1/printer-models), or a whole profile. Left
            out: the profile of the printer "print" names, else of the first configured printer,
            else z450. The job's params show it as applied: a built-in by name, any other in
            full. Naming a profile other than that of the printer "print" names is refused
            (field printer_model).
          oneOf:
            - {type: string, pattern: "^[A-Za-z0-9._-]{1,64}$", examples: [z450, projet-cjp-660pro, projet-cjp-860pro, hp-jet-fusion-580]}
            - {$ref: "#/components/schemas/PrinterProfile"}
        layer_mm:
          type: number
          description: one of the printer profile's layer_mm; its first by default (0.102 on the z450)
        texture:
          type: object
          additionalProperties: false
          description: |
            Textured input: where the counter-shading is computed. texel (the default): at
            shading points texel_mm apart at the printed size (never finer than the texture's
            own texels), occlusion traced there; vertex: at the scan's vertices, interpolated
            to the texels (13 to 20 times faster on the 35k-vertex bunny at 50 mm).
          properties:
            resolution: {type: string, enum: [texel, vertex], default: texel}
            texel_mm: {type: number, minimum: 0.02, maximum: 10, default: 0.1}
        seed: {type: integer}
        print:
          type: object
          description: |
            Send the job to this printer once it succeeds (exactly once, also across a
            restart). An unknown printer is a 400 naming print.printer, before the upload is
            stored.
          required: [printer]
          additionalProperties: false
          properties:
            printer: {type: string}
    PrintRequest:
      type: object
      required: [printer]
      additionalProperties: false
      properties:
        printer: {type: string, description: a configured printer's name (GET /api/v1/printers)}
    JobSpoolEntry:
      type: [object, "null"]
      description: The job's newest spool entry; null until it is sent to a printer.
      required: [id, printer, state]
      properties:
        id: {type: integer, minimum: 1}
        printer: {type: string}
        state: {$ref: "#/components/schemas/SpoolState"}
    PrinterState:
      type: string
      enum: [idle, busy, offline]
      description: busy = sending a print; offline = the last attempt found it unreachable (retried)
    Printer:
      type: object
      required: [name, uri, model, profile, state, last_error, queue_length]
      properties:
        name: {type: string, pattern: "^[A-Za-z0-9._-]{1,64}$"}
        uri: {type: string, description: 'device URI as configured: hotfolder:/path[?pickup_timeout_s=N] or usb://VID:PID[?serial=S]'}
        model: {type: string, description: the name of its printer profile}
        profile: {$ref: "#/components/schemas/PrinterModel"}
        state: {$ref: "#/components/schemas/PrinterState"}
        last_error: {type: string, description: the last failed or retried attempt's message; "" if none}
        queue_length: {type: integer, minimum: 0, description: pending + sending entries}
    PrinterProfile:
      type: object
      description: |
        A printer profile of one's own, as the printer config's "profiles" and a job's
        printer_model take it (engine/printers/printer_profile.h; deploy/printers.md).
      additionalProperties: false
      required: [name, volume_mm, layer_mm, speed, formats]
      properties:
        name: {type: string, pattern: "^[A-Za-z0-9._-]{1,64}$"}
        description: {type: string}
        volume_mm:
          type: array
          description: build volume X, Y, Z in mm
          items: {type: number, exclusiveMinimum: 0, maximum: 10000}
          minItems: 3
          maxItems: 3
        layer_mm:
          type: array
          description: layer thicknesses in mm, the default first
          items: {type: number, exclusiveMinimum: 0, maximum: 10}
          minItems: 1
          maxItems: 16
        speed:
          type: object
          description: slowest, nominal, fastest; one of the two units
          minProperties: 1
          maxProperties: 1
          properties:
            layers_per_minute: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 3, maxItems: 3}
            mm_per_hour: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 3, maxItems: 3}
        post_print_minutes: {type: number, minimum: 0, maximum: 10080, default: 0}
        formats:
          type: array
          items: {type: string, enum: [vrml, ply, 3mf, obj]}
          minItems: 1
    PrinterModel:
      type: object
      description: A printer profile as the server shows it.
      required: [name, description, volume_mm, printer-volume-supported, layer_mm, formats, speed, post_print_minutes]
      properties:
        name: {type: string}
        description: {type: string}
        volume_mm:
          type: object
          required: [x, y, z]
          properties:
            x: {type: number}
            y: {type: number}
            z: {type: number}
        printer-volume-supported:
          type: object
          description: The build volume as IPP 3D printing (PWG 5100.21) gives it, in hundredths of a millimetre.
          required: [x-dimension, y-dimension, z-dimension]
          properties:
            x-dimension: {type: integer}
            y-dimension: {type: integer}
            z-dimension: {type: integer}
        layer_mm: {type: array, items: {type: number}, description: the default first}
        formats: {type: array, items: {type: string, enum: [vrml, ply, 3mf, obj]}, description: "colour file formats, preferred first"}
        speed:
          type: object
          required: [unit, slowest, nominal, fastest]
          properties:
            unit: {type: string, enum: [layers_per_minute, mm_per_hour]}
            slowest: {type: number}
            nominal: {type: number}
            fastest: {type: number}
        post_print_minutes: {type: number, description: drying or cooling before the part can be taken out}
    PrinterModelList:
      type: object
      required: [printer_models, default]
      properties:
        printer_models:
          type: array
          description: the built-in profiles, then the server config's own
          items: {$ref: "#/components/schemas/PrinterModel"}
        default: {type: string, description: the profile of a job that names neither printer_model nor a printer}
    PrinterList:
      type: object
      required: [printers]
      properties:
        printers:
          type: array
          items: {$ref: "#/components/schemas/Printer"}
    SpoolState:
      type: string
      enum: [pending, sending, completed, failed, canceled]
      description: IPP's job states; completed, failed and canceled are final
    JobTicket:
      type: object
      description: |
        What travels with the print (the hot folder's "<job>.<entry>.json"); members the
        report lacks are left out. The backend adds spool_entry when it sends.
      properties:
        job_id: {type: string}
        part_name: {type: string, description: the uploaded file's name}
        size_mm:
          type: array
          description: x, y, z of the printed part in mm
          items: {type: number}
          minItems: 3
          maxItems: 3
        layers: {type: integer}
        layer_mm: {type: number, description: layer thickness in mm}
        estimated_minutes: {type: number, description: nominal print time in minutes}
        drying_minutes: {type: number}
        params: {type: object, description: the engine's params as applied}
        printer_model: {type: string, description: the name of the printer's profile}
        parts:
          type: array
          description: a build's print only (its job_id is the build's id), the parts' job ids
          items: {type: string}
        spool_entry: {type: integer}
    SpoolEntry:
      type: object
      required: [id, job_id, printer, state, attempts, last_error, created_at, updated_at,
                 started_at, finished_at, next_attempt_at, cancel_requested, queue_ms, run_ms,
                 ticket]
      properties:
        id: {type: integer, minimum: 1}
        job_id: {type: string, pattern: "^[0-9a-f]{32}$"}
        printer: {type: string}
        state: {$ref: "#/components/schemas/SpoolState"}
        attempts: {type: integer, minimum: 0, description: sends started (a restart mid-send counts again)}
        last_error: {type: string, description: "the last attempt's message; empty if none"}
        created_at: {type: string, format: date-time}
        updated_at: {type: string, format: date-time}
        started_at: {type: [string, "null"], format: date-time, description: first send began}
        finished_at: {type: [string, "null"], format: date-time}
        next_attempt_at: {type: [string, "null"], format: date-time, description: "pending after a retry: not sent before this"}
        cancel_requested: {type: boolean}
        queue_ms: {type: [integer, "null"], description: milliseconds from created to the first send}
        run_ms: {type: [integer, "null"], description: milliseconds from the first send to finished}
        ticket: {$ref: "#/components/schemas/JobTicket"}
    SpoolEntryList:
      type: object
      required: [entries]
      properties:
        entries:
          type: array
          items: {$ref: "#/components/schemas/SpoolEntry"}
    BuildRequest:
      type: object
      required: [jobs]
      additionalProperties: false
      properties:
        jobs:
          type: array
          minItems: 1
          uniqueItems: true
          description: succeeded jobs, each once; their results are the build's parts
          items: {type: string}
        printer: {type: [string, "null"], description: the printer the build is for; its print goes there by default}
        gap_mm: {type: number, minimum: 0, maximum: 20, default: 2, description: least distance between parts and to the bed's walls}
        rotate: {type: string, enum: [quarter, none, free], default: quarter, description: "turns about Z the packer may use: quarter turns, none, or free (every 15 degrees)"}
    Build:
      type: object
      required: [id, state, stage, progress, jobs, printer, gap_mm, rotate, report,
                 left_over_jobs, builds_needed, error, cancel_requested, attempts, created_at,
                 started_at, finished_at, spool_entry]
      properties:
        id: {type: string, pattern: "^[0-9a-f]{32}$"}
        state: {$ref: "#/components/schemas/JobState"}
        stage: {type: string, description: 'read, packing, write; "" unless running'}
        progress: {type: number, minimum: 0, maximum: 1, description: of the current stage}
        jobs:
          type: array
          items: {type: string}
        printer: {type: [string, "null"]}
        gap_mm: {type: number}
        rotate: {type: string, enum: [quarter, none, free]}
        report:
          description: null until succeeded
          oneOf:
            - {$ref: "#/components/schemas/BuildReport"}
            - {type: "null"}
        left_over_jobs:
          type: array
          description: jobs that did not fit this build; plan another build with them
          items: {type: string}
        builds_needed: {type: [integer, "null"], description: builds all the jobs need; once succeeded}
        error: {$ref: "#/components/schemas/JobError"}
        cancel_requested: {type: boolean}
        attempts: {type: integer, description: runs started; a restart mid-run counts again}
        created_at: {type: string, format: date-time}
        started_at: {type: [string, "null"], format: date-time}
        finished_at: {type: [string, "null"], format: date-time}
        spool_entry: {$ref: "#/components/schemas/JobSpoolEntry"}
    BuildList:
      type: object
      required: [builds]
      properties:
        builds:
          type: array
          items: {$ref: "#/components/schemas/Build"}
    BuildReport:
      type: object
      required: [parts, height_mm, layer_mm, layers, print_minutes, drying_minutes,
                 packing_density, one_by_one]
      properties:
        parts:
          type: array
          description: in placement order; take them out in reverse
          items:
            type: object
            required: [job_id, rotation_deg, offset_mm, size_mm]
            properties:
              job_id: {type: string}
              rotation_deg: {type: integer, minimum: 0, maximum: 345, multipleOf: 15, description: "counter-clockwise about +Z, before the offset: 0 with rotate none, a multiple of 90 with quarter, of 15 with free"}
              offset_mm:
                type: array
                description: where the turned part's bounding-box minimum sits in the build
                items: {type: number}
                minItems: 3
                maxItems: 3
              size_mm:
                type: array
                items: {type: number}
                minItems: 3
                maxItems: 3
        height_mm: {type: number, description: the highest part's top}
        layer_mm: {type: number}
        layers: {type: integer, description: ceil(height_mm / layer_mm)}
        print_minutes:
          type: object
          properties:
            nominal: {type: number, description: at 3.3 layers per minute}
            fastest: {type: number, description: at 4}
            slowest: {type: number, description: at 2}
        drying_minutes: {type: number}
        bed_used_mm:
          type: array
          description: x, y of the rectangle the footprints cover
          items: {type: number}
        parts_volume_cm3: {type: number}
        packing_density: {type: number, description: "parts' volume / (bed X x bed Y x height_mm)"}
        one_by_one:
          type: object
          description: the same parts printed one by one, each at its own height with its own drying
          properties:
            layers: {type: integer}
            print_minutes: {type: number, description: nominal}
            drying_minutes: {type: number}
        printer: {type: string}
        build_volume_mm:
          type: array
          items: {type: number}
        gap_mm: {type: number}
        voxel_mm: {type: number}
        margin_mm: {type: number}
        rotate: {type: string}
        rotate_step_deg: {type: [integer, "null"], description: "the step between allowed turns: 90 (quarter), 15 (free), null (none)"}
    SpoolConflict:
      allOf:
        - {$ref: "#/components/schemas/Error"}
        - type: object
          properties:
            spool_entry: {$ref: "#/components/schemas/SpoolEntry"}
