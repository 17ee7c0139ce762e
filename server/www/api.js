// Talking to the job service: the token, JSON calls, the upload with progress and the job's
// event stream. Every request carries "Authorization: Bearer" once the server asked for a
// token; EventSource cannot send that header, so the event stream is read with fetch.

const TOKEN_KEY = "countershade.token";

/// An answer that was not 2xx, with the API's error document when there was one.
export class ApiError extends Error {
  constructor(status, body, retryAfterSeconds) {
    const error = (body && body.error) || {};
    super(error.message || `the server answered ${status}`);
    this.status = status;
    this.code = error.code || "";
    this.field = error.field || "";
    this.retryAfterSeconds = retryAfterSeconds;
  }
}

let askForToken = async () => null;

/// The page supplies the prompt: called with a message, resolves with the token typed.
export function setTokenPrompt(prompt) {
  askForToken = prompt;
}

function authHeaders() {
  const token = sessionStorage.getItem(TOKEN_KEY);
  return token ? { Authorization: `Bearer ${token}` } : {};
}

// On 401, asks for a token (saying whether the last one was refused) and lets the caller retry.
async function handleUnauthorized() {
  const hadToken = sessionStorage.getItem(TOKEN_KEY) !== null;
  const token = await askForToken(
    hadToken ? "The server did not accept that token. Check it and try again."
             : "This server needs an access token. Ask the lab's administrator for one.");
  if (!token) return false;
  sessionStorage.setItem(TOKEN_KEY, token);
  return true;
}

async function errorOf(response) {
  let body = null;
  try {
    body = await response.json();
  } catch {
    // Not JSON (a proxy's page, say): the status alone.
  }
  const retry = Number(response.headers.get("Retry-After")) || undefined;
  return new ApiError(response.status, body, retry);
}

/// fetch with the token; asks for a token and retries on 401. Throws ApiError when not ok.
export async function apiFetch(path, options = {}) {
  for (;;) {
    const headers = { ...(options.headers || {}), ...authHeaders() };
    const response = await fetch(path, { ...options, headers });
    if (response.status === 401 && (await handleUnauthorized())) continue;
    if (!response.ok) throw await errorOf(response);
    return response;
  }
}

export async function getJson(path) {
  return (await apiFetch(path, { headers: { Accept: "application/json" } })).json();
}

export async function postJson(path, body) {
  const response = await apiFetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify(body),
  });
  return response.json();
}

/// The body of a GET as a blob (previews, downloads: <img> and <a> cannot send the token).
export async function getBlob(path) {
  return (await apiFetch(path)).blob();
}

// One file (a mesh, or a ZIP: the server knows it by its bytes) is the raw body; several (a
// textured scan's mesh, material and images) go as one multipart request, a part each.
function uploadBody(files, params) {
  if (files.length === 1) return files[0];
  const form = new FormData();
  form.append("params", JSON.stringify(params));
  for (const file of files) form.append("file", file, file.name);
  return form;
}

function sendUpload(files, params, onProgress) {
  return new Promise((resolve, reject) => {
    const xhr = new XMLHttpRequest();
    if (files.length === 1) {
      xhr.open("POST", `/api/v1/jobs?filename=${encodeURIComponent(files[0].name)}`);
      xhr.setRequestHeader("Content-Type", "application/octet-stream");
      xhr.setRequestHeader("X-Countershade-Params", JSON.stringify(params));
    } else {
      xhr.open("POST", "/api/v1/jobs");  // the browser sets multipart/form-data's boundary
    }
    for (const [name, value] of Object.entries(authHeaders())) xhr.setRequestHeader(name, value);
    xhr.upload.onprogress = (event) => {
      if (event.lengthComputable) onProgress(event.loaded / event.total);
    };
    xhr.onload = () => {
      let body = null;
      try {
        body = JSON.parse(xhr.responseText);
      } catch {
        // not JSON
      }
      if (xhr.status === 201) {
        onProgress(1);
        resolve(body);
      } else {
        const retry = Number(xhr.getResponseHeader("Retry-After")) || undefined;
        reject(new ApiError(xhr.status, body, retry));
      }
    };
    // The server may refuse a large upload from its headers and close the connection before
    // the browser has sent the body; the browser then sees only a network error.
    xhr.onerror = () => reject(new ApiError(0, null));
    xhr.send(uploadBody(files, params));
  });
}

/// POST /api/v1/jobs with the files (an array: one mesh or ZIP, or a scan's files together);
/// onProgress(fraction) while it uploads. Resolves with the job (201); rejects with ApiError.
export async function uploadMesh(files, params, onProgress) {
  for (;;) {
    try {
      return await sendUpload(files, params, onProgress);
    } catch (error) {
      if (error.status === 401 && (await handleUnauthorized())) continue;
      throw error;
    }
  }
}

// One "id/event/data" block of text/event-stream.
function parseEventBlock(block) {
  const event = { id: "", type: "message", data: "" };
  const data = [];
  for (const line of block.split("\n")) {
    if (line === "" || line.startsWith(":")) continue;
    const colon = line.indexOf(":");
    const field = colon < 0 ? line : line.slice(0, colon);
    let value = colon < 0 ? "" : line.slice(colon + 1);
    if (value.startsWith(" ")) value = value.slice(1);
    if (field === "id") event.id = value;
    else if (field === "event") event.type = value;
    else if (field === "data") data.push(value);
  }
  if (data.length === 0) return null;
  event.data = data.join("\n");
  return event;
}

const TERMINAL = new Set(["succeeded", "failed", "canceled"]);

/// Follows GET /api/v1/jobs/{id}/events until the job ends, reconnecting with Last-Event-ID
/// when the connection drops. onEvent gets each JobEvent; resolves with the last one.
export async function followJobEvents(jobId, onEvent, signal) {
  let lastId = "";
  let last = null;
  let failures = 0;
  while (!signal || !signal.aborted) {
    try {
      const headers = { Accept: "text/event-stream" };
      if (lastId) headers["Last-Event-ID"] = lastId;
      const response = await apiFetch(`/api/v1/jobs/${jobId}/events`, { headers, signal });
      const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
      let buffer = "";
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buffer += value.replace(/\r\n?/g, "\n");
        let end;
        while ((end = buffer.indexOf("\n\n")) >= 0) {
          const parsed = parseEventBlock(buffer.slice(0, end));
          buffer = buffer.slice(end + 2);
          if (!parsed) continue;
          if (parsed.id) lastId = parsed.id;
          last = JSON.parse(parsed.data);
          failures = 0;
          onEvent(last);
        }
      }
      if (last && TERMINAL.has(last.state)) return last;
    } catch (error) {
      if (error.name === "AbortError" || error instanceof ApiError) throw error;
      if (++failures > 5) throw error;
    }
    await new Promise((resolve) => setTimeout(resolve, 1000));
  }
  return last;
}
