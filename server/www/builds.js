// One build from several finished jobs (issue 14): the jobs ticked in "Recent jobs" are
// packed on the server into one Z450 build (POST /api/v1/builds); the page follows the plan,
// shows the build from above and from the front, its height, layers and print time against
// printing the parts one by one, and sends it to a printer as one print.

import { getBlob, getJson, postJson } from "./api.js";
import { fillDefinitions, formatMinutes } from "./results.js";

const $ = (id) => document.getElementById(id);

const POLL_MS = 500;
const ticked = new Set();  // job ids
let shownBuild = null;
let pictureUrls = [];
let planRequest = 0;
let pictureLoad = 0;  // the newest loadPictures; an older one's pictures are dropped

/// "2 parts in 1 build of 52 mm: 2 h 40 min instead of 12 h 20 min", from a succeeded build's
/// report (print and drying minutes, the nominal speed) and its left-over jobs.
export function buildSummary(build) {
  const r = build.report;
  const parts = r.parts.length;
  const together = r.print_minutes.nominal + r.drying_minutes;
  const alone = r.one_by_one.print_minutes + r.one_by_one.drying_minutes;
  const words = `${parts} ${parts === 1 ? "part" : "parts"} in 1 build of `
    + `${Math.round(r.height_mm)} mm: ${formatMinutes(together)} instead of ${formatMinutes(alone)}`;
  const left = build.left_over_jobs.length;
  if (left === 0) return words;
  return `${words}. ${left} ${left === 1 ? "job does" : "jobs do"} not fit this build `
    + `(${build.builds_needed} builds are needed for all of them): plan another build with `
    + `${left === 1 ? "it" : "them"}.`;
}

/// [term, description] pairs for the build's details.
export function buildRows(build) {
  const r = build.report;
  return [
    ["Height", `${r.height_mm.toFixed(1)} mm, ${r.layers} layers of ${r.layer_mm} mm`],
    ["Print time", `${formatMinutes(r.print_minutes.fastest)} to ${formatMinutes(r.print_minutes.slowest)}`
      + `, then ${formatMinutes(r.drying_minutes)} of drying`],
    ["One by one", `${r.one_by_one.layers} layers, ${formatMinutes(r.one_by_one.print_minutes)}`
      + ` and ${formatMinutes(r.one_by_one.drying_minutes)} of drying`],
    ["Powder filled", `${(100 * r.packing_density).toFixed(1)} % of the build's volume is parts`],
  ];
}

function showError(text) {
  $("build-error").textContent = text;
}

function updatePlanButton() {
  const button = $("plan-build");
  button.disabled = ticked.size < 2;
  button.textContent = ticked.size < 2 ? "Plan one build (tick two or more done jobs)"
    : `Plan one build of ${ticked.size} jobs`;
}

/// The "include in a build" box of a job row: only a succeeded job can be a part.
export function buildCheckbox(job) {
  const cell = document.createElement("td");
  if (job.state !== "succeeded") return cell;
  const box = document.createElement("input");
  box.type = "checkbox";
  box.checked = ticked.has(job.id);
  box.dataset.jobId = job.id;
  box.setAttribute("aria-label", `Include ${job.filename} in a build`);
  box.addEventListener("change", () => {
    if (box.checked) ticked.add(job.id);
    else ticked.delete(job.id);
    updatePlanButton();
  });
  cell.append(box);
  return cell;
}

/// After the list is redrawn: forgets ticks of jobs no longer listed as succeeded.
export function keepTicksOf(jobs) {
  const listed = new Set(jobs.filter((j) => j.state === "succeeded").map((j) => j.id));
  for (const id of [...ticked]) if (!listed.has(id)) ticked.delete(id);
  updatePlanButton();
}

/// Fills the build's printer list; hides "send build to printer" when there are none.
export function showBuildPrinters(printers, label) {
  $("build-printer-select").replaceChildren(...printers.map((p) => new Option(label(p), p.name)));
  $("build-print-form").hidden = printers.length === 0;
}

/// Forgets the pictures shown and any still on their way (a newer plan supersedes them).
function clearPictures() {
  ++pictureLoad;
  for (const url of pictureUrls) URL.revokeObjectURL(url);
  pictureUrls = [];
  for (const view of ["top", "front"]) {
    const img = $(`build-${view}`);
    img.onload = null;
    img.removeAttribute("src");
    delete img.dataset.loaded;
    delete img.dataset.buildId;
  }
}

async function loadPictures(build) {
  clearPictures();
  const load = pictureLoad;
  for (const view of ["top", "front"]) {
    const img = $(`build-${view}`);
    try {
      const blob = await getBlob(`/api/v1/builds/${build.id}/preview.png?view=${view}`);
      // A picture of an earlier plan that arrives after a newer one began would show the wrong
      // build beside the newer one's words: dropped, as is the rest of that load.
      if (load !== pictureLoad) return;
      const url = URL.createObjectURL(blob);
      pictureUrls.push(url);
      img.onload = () => {
        img.dataset.loaded = view;
        img.dataset.buildId = build.id;
      };
      img.src = url;
    } catch (error) {
      if (load !== pictureLoad) return;
      showError(`The picture of the build from the ${view} could not be loaded: ${error.message}`);
    }
  }
}

function showBuild(build) {
  shownBuild = build;
  $("build-status").textContent = buildSummary(build);
  $("build-status").dataset.state = "succeeded";
  fillDefinitions($("build-details"), buildRows(build));
  $("build-result").hidden = false;
  $("build-print-status").textContent = "";
  $("build-print-error").textContent = "";
  loadPictures(build);
}

const STAGE_WORDS = { read: "reading the parts", packing: "packing", write: "writing the build" };

/// Follows a build until it is planned or has failed; a newer plan stops an older follow.
async function followBuild(id, request) {
  for (;;) {
    const build = await getJson(`/api/v1/builds/${id}`);
    if (request !== planRequest) return;
    if (build.state === "succeeded") {
      showBuild(build);
      return;
    }
    if (build.state === "failed" || build.state === "canceled") {
      $("build-status").textContent = "";
      showError(build.state === "canceled" ? "The build was canceled."
        : `The build could not be planned: ${build.error ? build.error.message : "no reason was given"}`);
      return;
    }
    const stage = STAGE_WORDS[build.stage] || "waiting for its turn";
    $("build-status").textContent = `Planning the build: ${stage}`
      + (build.stage ? ` (${Math.round(100 * build.progress)} %)` : "") + "…";
    await new Promise((resolve) => setTimeout(resolve, POLL_MS));
  }
}

async function planBuild() {
  const request = ++planRequest;
  showError("");
  shownBuild = null;
  clearPictures();
  $("build-panel").hidden = false;
  $("build-result").hidden = true;
  $("build-status").textContent = "Asking the server to plan the build…";
  delete $("build-status").dataset.state;
  try {
    const build = await postJson("/api/v1/builds", { jobs: [...ticked], gap_mm: 2, rotate: "quarter" });
    await followBuild(build.id, request);
  } catch (error) {
    if (request !== planRequest) return;
    $("build-status").textContent = "";
    showError(error.code === "part_too_large"
      ? `One of the parts is too large for the printer's build volume: ${error.message}`
      : error.status === 409
        ? `Only finished jobs can go in a build: ${error.message}`
        : `The build could not be planned: ${error.message}`);
  }
}

async function sendBuild(event) {
  event.preventDefault();
  if (!shownBuild) return;
  const printer = $("build-printer-select").value;
  $("build-print-error").textContent = "";
  $("build-print-status").textContent = `Sending the build to ${printer}…`;
  try {
    const entry = await postJson(`/api/v1/builds/${shownBuild.id}/print`, { printer });
    $("build-print-status").textContent = `The build is queued for ${printer} (${entry.state || "pending"}).`;
  } catch (error) {
    $("build-print-status").textContent = "";
    $("build-print-error").textContent = error.code === "already_spooled"
      ? `This build is already waiting for ${printer}.`
      : `The build could not be sent: ${error.message}`;
  }
}

export function initBuilds() {
  $("plan-build").addEventListener("click", planBuild);
  $("build-print-form").addEventListener("submit", sendBuild);
  updatePlanButton();
}
