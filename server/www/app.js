// The page's main script: the form in words turned into job parameters, checked before the
// upload; the upload and job progress; errors next to what caused them; the recent jobs
// (ticked ones planned as one build in builds.js).

import {
  ApiError, apiFetch, followJobEvents, getJson, setTokenPrompt, uploadMesh,
} from "./api.js";
import {
  hideResult, initResults, printerLabel, showAutoPrint, showPrinters, showResult,
} from "./results.js";
import { buildCheckbox, initBuilds, keepTicksOf, showBuildPrinters } from "./builds.js";

const $ = (id) => document.getElementById(id);

// The printer profiles of GET /api/v1/printer-models by name, and the one the form is for: the
// auto-print printer's, else the chosen model, else the server's default. Until they load (or on
// a server without them) only the server checks the size.
let printerModels = new Map();
let defaultModelName = "";
let printerModelOf = new Map();  // printer name -> its profile's name (GET /api/v1/printers)

// The looks are strengths of the server's default amplitude, `optimised`, whose strength 1 is
// calibrated against a path tracer to make the print show the opaque object's detail
// (tests/fidelity/README.md): natural = that, subtle = half the correction, exaggerated = twice.
const STRENGTH_OF_LOOK = { subtle: 0.5, natural: 1.0, exaggerated: 2.0 };
const LIGHTING_OF_LIGHT = {
  // Colours for a print that may be seen under a cloudy sky or under lamps from above.
  anywhere: { model: "mixed", top_share: 0.5 },
  sky: { model: "uniform" },
  above: { model: "top" },
  // Light from one side, 20 degrees above the horizon (the paper's fig. 7).
  grazing: { model: "directional", direction: [0.94, 0, 0.34], spread_deg: 30 },
};

// The engine's stages in order, with their rough share of a job's time, for one bar (a scan
// without a texture has no texture stage: its bar steps over that share).
const STAGES = [
  ["read", "Reading the file", 0.05], ["prepare", "Cleaning the mesh", 0.05],
  ["size", "Sizing for the printer", 0.02], ["ambient_occlusion", "Computing the shading", 0.63],
  ["scattering", "Simulating the powder", 0.1], ["shading", "Choosing the colours", 0.03],
  ["texture", "Shading the texture", 0.05], ["detail_score", "Measuring the detail", 0.02],
  ["write", "Writing the print file", 0.05],
];

const STATE_WORDS = {
  queued: "waiting", running: "preparing", succeeded: "done", failed: "failed",
  canceled: "canceled",
};

let chosenFiles = [];  // one mesh, a ZIP, or a textured scan's files: sent in one request
let currentJobId = null;
let followAbort = null;

const errorIds = ["file-error", "height-error", "rays-error", "radius-error", "submit-error",
  "job-error"];

function clearErrors() {
  for (const id of errorIds) $(id).textContent = "";
}

function showError(id, text) {
  $(id).textContent = text;
}

function chooseFiles(files) {
  chosenFiles = Array.from(files || []);
  const megabytes = (chosenFiles.reduce((sum, file) => sum + file.size, 0) / 1e6).toFixed(1);
  $("file-chosen").textContent = chosenFiles.length === 0 ? ""
    : `${chosenFiles.map((file) => file.name).join(", ")} (${megabytes} MB)`;
  $("file-error").textContent = "";
}

/// The profile the job will be prepared for, or null when none is known.
function chosenModel() {
  const printer = $("auto-printer-input").value;
  const name = (printer && printerModelOf.get(printer)) || $("printer-model-input").value
    || defaultModelName;
  return printerModels.get(name) || null;
}

/// "the ZCorp ZPrinter 450": a profile in words.
export function modelWords(model) {
  return `the ${model.description || model.name}`;
}

/// "up to 203 × 254 mm wide and deep and up to 204 mm high": a profile's limits in words.
export function limitWords(model) {
  const v = model.volume_mm;
  return `up to ${v.x} × ${v.y} mm wide and deep and up to ${v.z} mm high`;
}

/// The height field checked against the chosen printer's volume; an error text or "".
export function heightProblem(text, model = chosenModel()) {
  const height = Number(text);
  if (text.trim() === "" || !Number.isFinite(height)) return "Enter the print height in mm.";
  if (height <= 0) return "The height must be more than 0 mm.";
  const limit = model ? model.volume_mm.z : Infinity;
  if (height > limit) {
    const excess = (height - limit).toFixed(1).replace(/\.0$/, "");
    return `Does not fit the printer: ${modelWords(model)} prints at most ${limit} mm high, `
      + `so ${height} mm is ${excess} mm too tall.`;
  }
  return "";
}

/// The form's limits for the chosen profile: the help text, the height's maximum and the layers.
function showModelLimits() {
  const model = chosenModel();
  if (!model) return;
  $("height-help").textContent = `${modelWords(model)[0].toUpperCase()}${modelWords(model).slice(1)}`
    + ` builds parts ${limitWords(model)}.`;
  $("height-input").max = String(model.volume_mm.z);
  const layers = model.layer_mm;
  const thinnest = Math.min(...layers);
  const thickest = Math.max(...layers);
  const word = (mm) => (layers.length < 2 ? "" : mm === thickest ? " (faster)"
    : mm === thinnest ? " (finer)" : "");
  $("layer-input").replaceChildren(...layers.map((mm, i) => new Option(`${mm} mm${word(mm)}`,
    String(mm), i === 0, i === 0)));
  $("printer-model-input").disabled = Boolean($("auto-printer-input").value);
  if ($("auto-printer-input").value) $("printer-model-input").value = model.name;
  const heightText = $("height-input").value;
  showError("height-error", heightText ? heightProblem(heightText, model) : "");
}

function numberProblem(text, min, max, what) {
  const value = Number(text);
  if (text.trim() === "" || !Number.isFinite(value) || value < min || value > max) {
    return `${what} must be between ${min} and ${max}.`;
  }
  return "";
}

// The job's params from the form, or null after showing what is wrong next to it.
function paramsFromForm() {
  let ok = true;
  const check = (id, problem) => {
    if (problem) {
      showError(id, problem);
      ok = false;
    }
  };
  check("file-error", chosenFiles.length > 0 ? "" : "Choose a mesh file first.");
  check("height-error", heightProblem($("height-input").value));
  const rays = $("rays-input").value;
  check("rays-error", numberProblem(rays, 16, 65536, "Rays per point")
    || (Number.isInteger(Number(rays)) ? "" : "Rays per point must be a whole number."));
  check("radius-error", numberProblem($("radius-input").value, 0, 50, "The scattering radius"));
  if (!ok) return null;
  const look = document.querySelector("input[name=look]:checked").value;
  const light = document.querySelector("input[name=light]:checked").value;
  const params = {
    height_mm: Number($("height-input").value),
    orient: $("orient-input").value,
    strength: STRENGTH_OF_LOOK[look],
    lighting: LIGHTING_OF_LIGHT[light],
    rays: Number(rays),
    scattering: { radius_mm: Number($("radius-input").value) },
  };
  // Empty until the printer models load: the printer's default layer.
  if ($("layer-input").value) params.layer_mm = Number($("layer-input").value);
  // With a printer to print on, the server prepares the job for that printer's profile.
  const printer = $("auto-printer-input").value;
  if (printer) {
    params.print = { printer };
  } else if ($("printer-model-input").value) {
    params.printer_model = $("printer-model-input").value;
  }
  return params;
}

// Where an upload's refusal belongs on the page, in plain words.
function showUploadError(error) {
  if (!(error instanceof ApiError)) {
    showError("submit-error", `Something went wrong: ${error.message}`);
    return;
  }
  const fieldErrors = {
    height_mm: "height-error", rays: "rays-error", "scattering.radius_mm": "radius-error",
  };
  switch (error.status) {
    case 0:
      showError("file-error", "The upload was cut off: the file may be too large for the "
        + "server, or the server cannot be reached.");
      return;
    case 413:
      showError("file-error", `This file is too large for the server: ${error.message}.`);
      return;
    case 415:
      showError("file-error", "This is not a mesh file the service can read: it takes PLY, "
        + `OBJ, OFF, STL, Draco, VRML and glTF files. (${error.message})`);
      return;
    case 400:
      // The files together, or the ZIP, are refused as they are (an unsafe name in the ZIP,
      // two files of one name): the message says which.
      if (error.field === "file" || error.field === "main") {
        showError("file-error", `These files cannot be taken: ${error.message}`);
      } else {
        showError(fieldErrors[error.field] || "submit-error", error.message);
      }
      return;
    case 422:
      if (error.field === "file" && /^(zip_|no_mesh)/.test(error.code || "")) {
        showError("file-error", `These files cannot be taken: ${error.message}`);
        return;
      }
      if (error.field === "main") {
        showError("file-error", `${error.message}. Drop the mesh with only the files it needs.`);
        return;
      }
      if (error.code === "does_not_fit") showError("height-error", error.message);
      else showError("file-error", `The file looks like a mesh but cannot be read: ${error.message}`);
      return;
    case 503:
      showError("submit-error", "The server is busy with other jobs. Try again "
        + (error.retryAfterSeconds ? `in ${error.retryAfterSeconds} seconds.` : "in a while."));
      return;
    case 507:
      showError("submit-error", `The server has no room to store the file. ${error.message}`);
      return;
    default:
      showError(fieldErrors[error.field] || "submit-error", error.message);
  }
}

function stageWords(stage) {
  const found = STAGES.find(([name]) => name === stage);
  return found ? found[1] : stage;
}

// The whole job's fraction from the current stage and its own fraction.
function overallProgress(stage, fraction) {
  let done = 0;
  for (const [name, , share] of STAGES) {
    if (name === stage) return Math.min(1, done + share * fraction);
    done += share;
  }
  return done;
}

function showJobEvent(event) {
  const bar = $("job-progress");
  if (event.state === "queued") {
    $("job-text").textContent = "Waiting for the printer preparation to start…";
  } else if (event.state === "running") {
    const overall = overallProgress(event.stage, event.progress);
    bar.value = overall;
    $("job-text").textContent = `${stageWords(event.stage)}: ${Math.round(overall * 100)} %`;
  } else if (event.state === "succeeded") {
    bar.value = 1;
    $("job-text").textContent = "Done: 100 %";
  } else {
    $("job-text").textContent = STATE_WORDS[event.state] || event.state;
  }
}

function showJobFailure(error) {
  const message = (error && error.message) || "no reason was given";
  if (error && error.code === "does_not_fit") {
    const model = chosenModel();
    showError("height-error", `At this height the part does not fit ${model ? modelWords(model)
      : "the printer"}: ${message}`);
  }
  showError("job-error", `The job failed: ${message}`);
}

async function followJob(jobId) {
  if (followAbort) followAbort.abort();
  followAbort = new AbortController();
  currentJobId = jobId;
  $("progress-panel").hidden = false;
  $("cancel-button").hidden = false;
  $("job-error").textContent = "";
  $("job-progress").value = 0;
  // The result shows at "succeeded"; a job whose automatic print waits for room keeps its
  // stream open, and its auto_print events say how the print waits until it is sent.
  let resultShown = null;
  const showSucceeded = () => {
    resultShown = resultShown || getJson(`/api/v1/jobs/${jobId}`).then(showResult);
    return resultShown;
  };
  const onEvent = (event) => {
    if (event.type === "auto_print") {
      showSucceeded().then(() => showAutoPrint(event.auto_print_retry));
      return;
    }
    showJobEvent(event);
    if (event.type === "state" && event.state === "succeeded") {
      $("cancel-button").hidden = true;
      showSucceeded().catch(() => {});
    }
  };
  try {
    const last = await followJobEvents(jobId, onEvent, followAbort.signal);
    $("cancel-button").hidden = true;
    refreshJobs();
    if (!last) return;
    if (last.state === "succeeded") await showSucceeded();
    else if (last.state === "failed") showJobFailure(last.error);
    else if (last.state === "canceled") showError("job-error", "The job was canceled.");
  } catch (error) {
    if (error.name === "AbortError") return;
    showError("job-error", `Lost track of the job: ${error.message}`);
  }
}

async function submitJob(event) {
  event.preventDefault();
  clearErrors();
  const params = paramsFromForm();
  if (!params) return;
  hideResult();
  if (followAbort) followAbort.abort();  // the page now shows this upload, not the last job
  $("cancel-button").hidden = true;
  $("progress-panel").hidden = false;
  $("upload-progress").value = 0;
  $("upload-text").textContent = "0 %";
  $("job-progress").value = 0;
  $("job-text").textContent = "";
  $("submit-button").disabled = true;
  try {
    const job = await uploadMesh(chosenFiles, params, (fraction) => {
      $("upload-progress").value = fraction;
      $("upload-text").textContent = `${Math.round(fraction * 100)} %`;
    });
    $("upload-text").textContent = "100 %: uploaded";
    refreshJobs();
    followJob(job.id);
  } catch (error) {
    $("upload-text").textContent = "not uploaded";
    showUploadError(error);
  } finally {
    $("submit-button").disabled = false;
  }
}

// Cancel only (POST .../cancel), never DELETE: a click that races the job's end must not
// remove the result; the server answers 409 already_finished instead.
async function cancelJob() {
  if (!currentJobId) return;
  try {
    await apiFetch(`/api/v1/jobs/${currentJobId}/cancel`, { method: "POST" });
  } catch (error) {
    if (error.code === "already_finished") {
      showError("job-error", "The job had already finished, so nothing was canceled.");
    } else {
      showError("job-error", `The job could not be canceled: ${error.message}`);
    }
  }
}

async function openJob(job) {
  clearErrors();
  if (job.state === "succeeded") {
    showResult(await getJson(`/api/v1/jobs/${job.id}`));
  } else if (job.state === "queued" || job.state === "running") {
    hideResult();
    followJob(job.id);
  } else if (job.state === "failed") {
    hideResult();
    $("progress-panel").hidden = false;
    showJobFailure(job.error);
  }
}

function jobRow(job) {
  const row = document.createElement("tr");
  const cells = [job.filename, STATE_WORDS[job.state] || job.state,
    new Date(job.created_at).toLocaleString()];
  for (const text of cells) {
    const cell = document.createElement("td");
    cell.textContent = text;
    row.append(cell);
  }
  row.dataset.state = job.state;
  row.prepend(buildCheckbox(job));
  const action = document.createElement("td");
  if (job.state !== "canceled") {
    const button = document.createElement("button");
    button.type = "button";
    button.textContent = job.state === "succeeded" ? "Show" : job.state === "failed" ? "Why" : "Follow";
    button.setAttribute("aria-label", `${button.textContent}: ${job.filename}`);
    button.addEventListener("click", () => openJob(job));
    action.append(button);
  }
  row.append(action);
  return row;
}

async function refreshJobs() {
  try {
    const page = await getJson("/api/v1/jobs?limit=10");
    $("jobs-table").tBodies[0].replaceChildren(...page.jobs.map(jobRow));
    keepTicksOf(page.jobs);
    $("jobs-error").textContent = page.jobs.length ? "" : "No jobs yet.";
  } catch (error) {
    $("jobs-error").textContent = `The list of jobs could not be loaded: ${error.message}`;
  }
}

async function loadPrinters() {
  let printers = [];
  try {
    printers = (await getJson("/api/v1/printers")).printers || [];
  } catch {
    // A server without the spooler: no printing from the page.
  }
  showPrinters(printers);
  showBuildPrinters(printers, printerLabel);
  printerModelOf = new Map(printers.map((p) => [p.name, p.model]));
  const select = $("auto-printer-input");
  select.replaceChildren(new Option("no, I will send it myself", ""),
    ...printers.map((p) => new Option(printerLabel(p), p.name)));
  select.closest(".field").hidden = printers.length === 0;
  showModelLimits();
}

/// The printer models the server knows, for the form's limits; the server's default chosen.
async function loadPrinterModels() {
  try {
    const list = await getJson("/api/v1/printer-models");
    printerModels = new Map(list.printer_models.map((m) => [m.name, m]));
    defaultModelName = list.default;
  } catch {
    // An older server: it checks the size itself.
    return;
  }
  const select = $("printer-model-input");
  select.replaceChildren(...[...printerModels.values()].map((m) => new Option(
    `${m.description || m.name} (${m.volume_mm.x} × ${m.volume_mm.y} × ${m.volume_mm.z} mm)`,
    m.name, m.name === defaultModelName, m.name === defaultModelName)));
  select.closest(".field").hidden = printerModels.size === 0;
  showModelLimits();
}

// The token prompt: shows the panel and resolves when a token is entered.
function promptForToken(message) {
  return new Promise((resolve) => {
    $("token-message").textContent = message;
    $("token-panel").hidden = false;
    $("token-input").value = "";
    $("token-input").focus();
    $("token-form").onsubmit = (event) => {
      event.preventDefault();
      const token = $("token-input").value.trim();
      if (!token) return;
      $("token-panel").hidden = true;
      resolve(token);
    };
  });
}

function initDropZone() {
  const zone = $("drop-zone");
  zone.addEventListener("dragover", (event) => {
    event.preventDefault();
    zone.classList.add("dragging");
  });
  zone.addEventListener("dragleave", () => zone.classList.remove("dragging"));
  zone.addEventListener("drop", (event) => {
    event.preventDefault();
    zone.classList.remove("dragging");
    if (event.dataTransfer.files.length > 0) chooseFiles(event.dataTransfer.files);
  });
}

function init() {
  setTokenPrompt(promptForToken);
  initResults();
  initBuilds();
  initDropZone();
  $("file-input").addEventListener("change", (event) => chooseFiles(event.target.files));
  $("height-input").addEventListener("input", () => {
    showError("height-error", $("height-input").value ? heightProblem($("height-input").value) : "");
  });
  $("job-form").addEventListener("submit", submitJob);
  $("cancel-button").addEventListener("click", cancelJob);
  $("refresh-jobs").addEventListener("click", refreshJobs);
  $("printer-model-input").addEventListener("change", showModelLimits);
  $("auto-printer-input").addEventListener("change", showModelLimits);
  refreshJobs().then(loadPrinterModels).then(loadPrinters);
}

init();
