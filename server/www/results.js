// A finished job on the page: the plain and enhanced previews, the detail score, the print
// estimates, the downloads and "send to printer".

import { getBlob, postJson } from "./api.js";

const $ = (id) => document.getElementById(id);

let shownJob = null;
let previewUrls = [];
let previewRequest = 0;

function formatMm(value) {
  return `${value.toFixed(value < 10 ? 1 : 0)}`;
}

/// "45 min", "2 h 05 min".
export function formatMinutes(minutes) {
  const rounded = Math.round(minutes);
  if (rounded < 60) return `${rounded} min`;
  const hours = Math.floor(rounded / 60);
  const rest = rounded % 60;
  return `${hours} h ${String(rest).padStart(2, "0")} min`;
}

/// "fine detail visible: 0.41 plain → 0.87 enhanced", from the report's detail_score.
export function scoreText(report) {
  const score = report && report.detail_score;
  if (!score || typeof score.plain !== "number" || typeof score.enhanced !== "number") return "";
  return `Fine detail visible: ${score.plain.toFixed(2)} plain → ${score.enhanced.toFixed(2)} enhanced`;
}

/// [term, description] pairs from the report's estimate.
export function estimateRows(report) {
  const e = report && report.estimate;
  if (!e) return [];
  const size = e.size_mm;
  const minutes = e.print_minutes;
  const rows = [
    ["Size", `${formatMm(size.x)} × ${formatMm(size.y)} × ${formatMm(size.z)} mm (width × depth × height)`
      + (e.shrunk_to_fit ? ", made smaller to fit the printer" : "")],
    ["Layers", `${e.layers} layers of ${e.layer_mm} mm`],
    ["Print time", `${formatMinutes(minutes.fastest)} to ${formatMinutes(minutes.slowest)}`],
    ["Drying", formatMinutes(e.drying_minutes)],
    ["Volume", `${e.volume_cm3.toFixed(1)} cm³ of powder`
      + (e.closed ? "" : " (the mesh is not closed: the volume is approximate)")],
  ];
  return rows;
}

/// Fills a <dl> with [term, description] pairs.
export function fillDefinitions(list, rows) {
  list.replaceChildren();
  for (const [term, text] of rows) {
    const dt = document.createElement("dt");
    dt.textContent = term;
    const dd = document.createElement("dd");
    dd.textContent = text;
    list.append(dt, dd);
  }
}

function renderEstimates(report) {
  fillDefinitions($("estimates"), estimateRows(report));
}

async function loadPreviews() {
  const job = shownJob;
  if (!job) return;
  const request = ++previewRequest;
  const view = $("view-select").value;
  $("preview-error").textContent = "";
  for (const kind of ["plain", "enhanced"]) {
    $(`preview-${kind}`).removeAttribute("src");
    $(`preview-${kind}`).dataset.loaded = "";
  }
  try {
    const blobs = await Promise.all(["plain", "enhanced"].map((kind) =>
      getBlob(`/api/v1/jobs/${job.id}/preview.png?kind=${kind}&view=${view}&size=512`)));
    if (request !== previewRequest) return;  // a newer view was chosen meanwhile
    previewUrls.forEach((url) => URL.revokeObjectURL(url));
    previewUrls = blobs.map((blob) => URL.createObjectURL(blob));
    ["plain", "enhanced"].forEach((kind, i) => {
      const img = $(`preview-${kind}`);
      img.onload = () => { img.dataset.loaded = view; };
      img.src = previewUrls[i];
      img.alt = `Preview of the ${kind} print, seen from the ${view}`;
    });
  } catch (error) {
    if (request === previewRequest) {
      $("preview-error").textContent = `The previews could not be made: ${error.message}`;
    }
  }
}

async function download(name) {
  const job = shownJob;
  $("download-error").textContent = "";
  try {
    const blob = await getBlob(`/api/v1/jobs/${job.id}/${name}`);
    const url = URL.createObjectURL(blob);
    const link = document.createElement("a");
    const base = job.filename.replace(/\.[^.]*$/, "") || job.id.slice(0, 8);
    link.href = url;
    link.download = `${base}-${name}`;
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(url), 60000);
  } catch (error) {
    $("download-error").textContent = `The download failed: ${error.message}`;
  }
}

async function sendToPrinter(event) {
  event.preventDefault();
  const printer = $("printer-select").value;
  $("print-error").textContent = "";
  $("print-status").textContent = `Sending to ${printer}…`;
  try {
    const entry = await postJson(`/api/v1/jobs/${shownJob.id}/print`, { printer });
    $("print-status").textContent = `Queued for ${printer} (${entry.state || "pending"}).`;
  } catch (error) {
    $("print-status").textContent = "";
    $("print-error").textContent = error.code === "unknown_printer"
      ? `The printer ${printer} is not known to the server.`
      : error.code === "already_spooled"
        ? `This job is already waiting for ${printer}.`
        : `The print could not be sent: ${error.message}`;
  }
}

/// "lab-z450 (idle)": a printer of GET /api/v1/printers in words.
export function printerLabel(printer) {
  const queued = printer.queue_length ? `, ${printer.queue_length} waiting` : "";
  return printer.state ? `${printer.name} (${printer.state}${queued})` : printer.name;
}

/// Fills the printer list; hides "send to printer" when there are none.
export function showPrinters(printers) {
  const select = $("printer-select");
  select.replaceChildren(...printers.map((p) => new Option(printerLabel(p), p.name)));
  $("print-box").hidden = printers.length === 0;
}

// Why an auto-print waits, in the words of the lab rather than of the spooler.
function autoPrintReason(lastError) {
  if (/spool is full/.test(lastError)) return "the print queue is full";
  if (/no printer named/.test(lastError)) return "that printer is no longer set up on the server";
  if (/stopping/.test(lastError)) return "the server was stopping";
  return lastError || "no reason was given";
}

/// The job's automatic print: waiting to be tried again (`retry`, the job's auto_print_retry),
/// or sent to the print queue (retry null, for a job that asked for a print).
export function showAutoPrint(retry) {
  const line = $("auto-print-status");
  const printer = shownJob && shownJob.params && shownJob.params.print
    ? shownJob.params.print.printer : "";
  if (retry) {
    const when = new Date(retry.next_attempt_at).toLocaleTimeString();
    const tries = retry.attempts === 1 ? "1 try" : `${retry.attempts} tries`;
    line.textContent = `Not sent to ${retry.printer} yet: ${autoPrintReason(retry.last_error)}. `
      + `The server tries again by itself at ${when} (${tries} so far); nothing to do here.`;
    line.dataset.state = "waiting";
  } else if (printer) {
    line.textContent = `Sent to the print queue of ${printer}.`;
    line.dataset.state = "spooled";
  } else {
    line.textContent = "";
    delete line.dataset.state;
  }
  line.hidden = line.textContent === "";
}

/// Shows a succeeded job (its document from GET /api/v1/jobs/{id}, with the report).
export function showResult(job) {
  shownJob = job;
  $("result-panel").hidden = false;
  $("result-name").textContent = job.filename;
  $("score").textContent = scoreText(job.report);
  renderEstimates(job.report);
  $("print-status").textContent = "";
  $("print-error").textContent = "";
  $("download-error").textContent = "";
  // A textured result: the VRML with its PNG(s), as ZPrint takes them.
  $("download-zip").hidden = !(job.results || []).includes("result.zip");
  showAutoPrint(job.auto_print_retry || null);
  if (!job.auto_print_retry && !job.spool_entry) $("auto-print-status").hidden = true;
  loadPreviews();
}

export function hideResult() {
  shownJob = null;
  $("result-panel").hidden = true;
}

export function initResults() {
  $("view-select").addEventListener("change", loadPreviews);
  $("download-wrl").addEventListener("click", () => download("result.wrl"));
  $("download-zip").addEventListener("click", () => download("result.zip"));
  $("download-ply").addEventListener("click", () => download("result.ply"));
  $("download-3mf").addEventListener("click", () => download("result.3mf"));
  $("download-report").addEventListener("click", () => download("report.json"));
  $("print-form").addEventListener("submit", sendToPrinter);
}
