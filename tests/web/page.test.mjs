// The web page in a real browser: Debian's chromium driven by playwright-core, against the real
// countershade-server started here on a free loopback port with a temporary data dir.
// Environment (set by tests/web/CMakeLists.txt): COUNTERSHADE_SERVER (the binary),
// COUNTERSHADE_SHARED_MESHES (../shared/meshes), COUNTERSHADE_SCREENSHOTS (artefact dir).
import { after, before, test } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import {
  existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync,
} from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

import { chromium } from "playwright-core";

const SERVER = process.env.COUNTERSHADE_SERVER;
const MESHES = process.env.COUNTERSHADE_SHARED_MESHES || "";
const SCREENSHOTS = process.env.COUNTERSHADE_SCREENSHOTS || join(tmpdir(), "countershade-screenshots");
const BUNNY = join(MESHES, "stanford-bunny.obj");
const TOKEN = "web-test-token-0123456789abcdef";

const temp = mkdtempSync(join(tmpdir(), "countershade-web-"));
const servers = [];
let context;

// Starts countershade-server on port 0 and resolves with its URL once it prints it.
function startServer(name, extraArgs = []) {
  const dataDir = join(temp, name);
  mkdirSync(dataDir);
  const child = spawn(SERVER, ["--listen", "127.0.0.1:0", "--data-dir", dataDir, ...extraArgs],
    { stdio: ["ignore", "pipe", "pipe"] });
  servers.push(child);
  let log = "";
  child.stderr.on("data", (chunk) => { log += chunk; });
  return new Promise((resolve, reject) => {
    let out = "";
    child.stdout.on("data", (chunk) => {
      out += chunk;
      const found = out.match(/listening on (http:\/\/\S+)/);
      if (found) resolve(found[1]);
    });
    child.on("exit", (code) => reject(new Error(`${name} server exited ${code}: ${log}`)));
  });
}

// A closed cube, 20 units a side, as OBJ: small and quick for the checks that need any mesh.
function writeCubeObj(path) {
  const v = [];
  for (const x of [0, 20]) for (const y of [0, 20]) for (const z of [0, 20]) v.push(`v ${x} ${y} ${z}`);
  // Vertex index = 1 + 4x + 2y + z (x, y, z in {0, 1}); faces wound outwards.
  const f = ["1 2 4 3", "5 7 8 6", "1 5 6 2", "3 4 8 7", "1 3 7 5", "2 6 8 4"].map((q) => {
    const [a, b, c, d] = q.split(" ");
    return `f ${a} ${b} ${c}\nf ${a} ${c} ${d}`;
  });
  writeFileSync(path, `${v.join("\n")}\n${f.join("\n")}\n`);
}

// An N x N grid of smooth bumps (N^2 vertices, 30 units high) as OBJ: at many rays, enough
// work to keep a job running while the test fills the queue.
function writeGridObj(path, n) {
  const lines = [];
  for (let i = 0; i < n; ++i) {
    for (let j = 0; j < n; ++j) lines.push(`v ${i} ${j} ${(30 * Math.sin(i / 7) * Math.cos(j / 7)).toFixed(3)}`);
  }
  for (let i = 0; i + 1 < n; ++i) {
    for (let j = 0; j + 1 < n; ++j) {
      const a = i * n + j + 1;
      lines.push(`f ${a} ${a + n} ${a + n + 1}`, `f ${a} ${a + n + 1} ${a + 1}`);
    }
  }
  writeFileSync(path, `${lines.join("\n")}\n`);
}

async function screenshot(page, name) {
  await page.screenshot({ path: join(SCREENSHOTS, `${name}.png`), fullPage: true });
}

// Mean and variance of the grey level of a loaded <img>, drawn into a canvas in the page.
function imageStatistics(page, selector) {
  return page.$eval(selector, (img) => {
    const canvas = document.createElement("canvas");
    canvas.width = img.naturalWidth;
    canvas.height = img.naturalHeight;
    const g = canvas.getContext("2d");
    g.drawImage(img, 0, 0);
    const { data } = g.getImageData(0, 0, canvas.width, canvas.height);
    let sum = 0;
    let sumSquares = 0;
    const n = data.length / 4;
    for (let i = 0; i < data.length; i += 4) {
      const grey = (data[i] + data[i + 1] + data[i + 2]) / 3;
      sum += grey;
      sumSquares += grey * grey;
    }
    const mean = sum / n;
    return { width: img.naturalWidth, mean, variance: sumSquares / n - mean * mean };
  });
}

// Records every text an element shows, to see a progress bar's intermediate states.
function recordTexts(page, id) {
  return page.evaluate((elementId) => {
    const element = document.getElementById(elementId);
    window.__texts = window.__texts || {};
    window.__texts[elementId] = [];
    new MutationObserver(() => window.__texts[elementId].push(element.textContent))
      .observe(element, { childList: true, characterData: true, subtree: true });
  }, id);
}

function recordedTexts(page, id) {
  return page.evaluate((elementId) => window.__texts[elementId], id);
}

// Each POST to /api/v1/jobs the page sends.
function countUploads(page) {
  const uploads = [];
  page.on("request", (request) => {
    if (request.method() === "POST" && new URL(request.url()).pathname === "/api/v1/jobs") {
      uploads.push(request);
    }
  });
  return uploads;
}

// The one VRML file a hot-folder printer received, once it is there (up to 30 s).
async function printedVrml(hotFolder) {
  const deadline = Date.now() + 30_000;
  let printed = [];
  while (printed.length === 0 && Date.now() < deadline) {
    printed = readdirSync(hotFolder).filter((name) => name.endsWith(".wrl"));
    await new Promise((resolve) => setTimeout(resolve, 200));
  }
  assert.equal(printed.length, 1, "one print file in the hot folder");
  return readFileSync(join(hotFolder, printed[0]), "utf8");
}

let baseUrl;
let cubePath;

before(async () => {
  assert.ok(SERVER && existsSync(SERVER), `COUNTERSHADE_SERVER (${SERVER}) must be the built server`);
  mkdirSync(SCREENSHOTS, { recursive: true });
  cubePath = join(temp, "cube.obj");
  writeCubeObj(cubePath);
  writeFileSync(join(temp, "notes.txt"), "These are the curator's notes, not a mesh.\n");
  baseUrl = await startServer("open");
  context = await chromium.launchPersistentContext(join(temp, "chromium-profile"), {
    executablePath: "/usr/bin/chromium",
    headless: true,
    acceptDownloads: true,
    viewport: { width: 1280, height: 900 },
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
  context.setDefaultTimeout(60_000);
});

after(async () => {
  if (context) await context.close();
  for (const child of servers) child.kill("SIGTERM");
  rmSync(temp, { recursive: true, force: true });
});

test("every control has a label, and the page serves as HTML", async () => {
  const page = await context.newPage();
  const response = await page.goto(baseUrl);
  assert.equal(response.status(), 200);
  assert.match(response.headers()["content-type"], /^text\/html/);
  const unlabeled = await page.$$eval("input, select, button, progress", (elements) =>
    elements.filter((e) => !(e.labels && e.labels.length) && !e.getAttribute("aria-label")
      && !e.textContent.trim()).map((e) => e.outerHTML));
  assert.deepEqual(unlabeled, []);
  await page.close();
});

test("a height beyond the build volume shows the fit error without uploading", async () => {
  const page = await context.newPage();
  const uploads = countUploads(page);
  await page.goto(baseUrl);
  // Dropped, not picked: a File in a DataTransfer, as a real drop delivers it.
  await page.dispatchEvent("#drop-zone", "drop", {
    dataTransfer: await page.evaluateHandle((text) => {
      const transfer = new DataTransfer();
      transfer.items.add(new File([text], "dropped-cube.obj"));
      return transfer;
    }, readFileSync(cubePath, "utf8")),
  });
  assert.match(await page.textContent("#file-chosen"), /^dropped-cube\.obj/);
  // The limits come from GET /api/v1/printer-models: the server's default, the Z450.
  await page.locator("#height-help", { hasText: "up to 204 mm high" }).waitFor();
  assert.match(await page.textContent("#height-help"),
    /^The ZCorp ZPrinter 450 builds parts up to 203 × 254 mm wide and deep and up to 204 mm high\.$/);
  await page.fill("#height-input", "250");
  await page.click("#submit-button");
  const error = page.locator("#height-error");
  await error.waitFor({ state: "visible" });
  const text = await error.textContent();
  assert.match(text, /204 mm high/);
  assert.match(text, /46 mm too tall/);
  assert.equal(await page.isHidden("#progress-panel"), true);
  await screenshot(page, "height-too-large");
  assert.equal(uploads.length, 0, "no upload may be sent for a part that cannot fit");
  await page.close();
});

test("another printer model shows its limits and layers, and the job is prepared for it",
  async () => {
    const page = await context.newPage();
    const uploads = countUploads(page);
    await page.goto(baseUrl);
    await page.locator("#height-help", { hasText: "up to 204 mm high" }).waitFor();
    const models = await page.$$eval("#printer-model-input option", (options) =>
      options.map((o) => o.value));
    assert.deepEqual(models, ["z450", "projet-cjp-660pro", "projet-cjp-860pro", "hp-jet-fusion-580"]);
    await page.selectOption("#printer-model-input", "hp-jet-fusion-580");
    await page.locator("#height-help", { hasText: "up to 248 mm high" }).waitFor();
    assert.match(await page.textContent("#height-help"),
      /^The HP Jet Fusion 580 Color builds parts up to 332 × 190 mm wide and deep and up to 248 mm high\.$/);
    assert.deepEqual(await page.$$eval("#layer-input option", (options) => options.map((o) => o.value)),
      ["0.08"]);
    // 250 mm is too tall for the HP's 248 mm, though the Z450's error would say 204.
    await page.setInputFiles("#file-input", cubePath);
    await page.fill("#height-input", "250");
    await page.click("#submit-button");
    await page.locator("#height-error", { hasText: "2 mm too tall" }).waitFor();
    assert.match(await page.textContent("#height-error"), /HP Jet Fusion 580 Color prints at most 248 mm high/);
    assert.equal(uploads.length, 0, "no upload may be sent for a part that cannot fit");
    await screenshot(page, "printer-model-hp");
    // 240 mm is within the HP's height: the job is sent for the HP at its layer, and the engine
    // measures the cube (as wide as high) against the HP's 190 mm Y, not the Z450's 254.
    await page.fill("#height-input", "240");
    await page.click("summary");
    await page.fill("#rays-input", "16");
    const [request] = await Promise.all([
      page.waitForRequest((r) => r.method() === "POST" && new URL(r.url()).pathname === "/api/v1/jobs"),
      page.click("#submit-button"),
    ]);
    const params = JSON.parse(request.headers()["x-countershade-params"]);
    assert.equal(params.printer_model, "hp-jet-fusion-580");
    assert.equal(params.layer_mm, 0.08);
    assert.equal(params.height_mm, 240);
    await page.locator("#job-error", { hasText: "The job failed" }).waitFor({ timeout: 60_000 });
    assert.match(await page.textContent("#height-error"),
      /does not fit the HP Jet Fusion 580 Color: .*Y is 240.0 mm, the limit is 190.0 mm \(50.0 mm too large\)/);
    await page.close();
  });

test("a part that fits in height but not in width fails with the engine's words, axis and excess",
  async () => {
    const page = await context.newPage();
    await page.goto(baseUrl);
    await page.locator("#height-help", { hasText: "up to 204 mm high" }).waitFor();
    await page.setInputFiles("#file-input", cubePath);
    await page.fill("#height-input", "204");  // the cube is as wide as high: X = 204 > 203 mm
    await page.click("summary");
    await page.fill("#rays-input", "16");
    await page.click("#submit-button");
    const jobError = page.locator("#job-error");
    await jobError.waitFor({ state: "visible" });
    assert.match(await jobError.textContent(), /^The job failed: part does not fit the build volume/);
    const heightError = await page.textContent("#height-error");
    assert.match(heightError, /X is 204.0 mm, the limit is 203.0 mm \(1.0 mm too large\)/);
    await screenshot(page, "does-not-fit-width");
    await page.close();
  });

test("a text file is refused in plain words next to the file picker", async () => {
  const page = await context.newPage();
  await page.goto(baseUrl);
  await page.setInputFiles("#file-input", join(temp, "notes.txt"));
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.request().method() === "POST"),
    page.click("#submit-button"),
  ]);
  assert.equal(response.status(), 415);
  const error = page.locator("#file-error");
  await error.waitFor({ state: "visible" });
  assert.match(await error.textContent(), /not a mesh file/);
  await screenshot(page, "not-a-mesh");
  await page.close();
});

test("the bunny: upload, job progress, previews, score, estimates, VRML and 3MF downloads",
  { skip: existsSync(BUNNY) ? false : `${BUNNY} is absent (the shared sample scans live in ../shared)` },
  async () => {
    const page = await context.newPage();
    await page.goto(baseUrl);
    await page.setInputFiles("#file-input", BUNNY);
    await page.fill("#height-input", "100");
    await page.selectOption("#orient-input", "y-up");  // the bunny's file has Y up
    await page.click("summary");
    await page.fill("#rays-input", "16");
    await recordTexts(page, "upload-text");
    await recordTexts(page, "job-text");
    await page.click("#submit-button");

    await page.locator("#result-panel").waitFor({ state: "visible", timeout: 120_000 });
    assert.equal(await page.$eval("#upload-progress", (p) => p.value), 1);
    assert.equal(await page.$eval("#job-progress", (p) => p.value), 1);
    const uploadTexts = await recordedTexts(page, "upload-text");
    assert.ok(uploadTexts.some((t) => t.startsWith("100 %")), uploadTexts.join(" | "));
    const jobTexts = await recordedTexts(page, "job-text");
    assert.ok(jobTexts.some((t) => /^Computing the shading: \d+ %/.test(t)), jobTexts.join(" | "));
    assert.equal(jobTexts.at(-1), "Done: 100 %");

    // The figures on the page are the report's.
    const jobId = await page.evaluate(async () => {
      const list = await (await fetch("/api/v1/jobs?limit=1")).json();
      return list.jobs[0].id;
    });
    const report = await (await fetch(`${baseUrl}/api/v1/jobs/${jobId}/report.json`)).json();
    const job = await (await fetch(`${baseUrl}/api/v1/jobs/${jobId}`)).json();
    assert.equal(job.params.orient, "y-up", "the page sends the orientation chosen");
    // Unless told the light, the colours serve a sky and lamps from above alike.
    assert.equal(report.params.lighting.model, "mixed", "the page's default light is 'anywhere'");
    assert.equal(report.params.lighting.top_share, 0.5);
    const { plain, enhanced } = report.detail_score;
    assert.equal(await page.textContent("#score"),
      `Fine detail visible: ${plain.toFixed(2)} plain → ${enhanced.toFixed(2)} enhanced`);
    const estimates = await page.textContent("#estimates");
    assert.match(estimates, new RegExp(`${report.estimate.layers} layers of 0.102 mm`));
    assert.match(estimates, /× 100 mm/);
    assert.match(estimates, /Print time\d+ (h|min)/);
    assert.match(estimates, /Drying/);
    assert.match(estimates, /cm³/);

    // Both previews are real pictures, and they differ (the colours are not uniform).
    await page.waitForFunction(() => ["plain", "enhanced"].every(
      (k) => document.getElementById(`preview-${k}`).dataset.loaded === "front"));
    const plainFront = await imageStatistics(page, "#preview-plain");
    const enhancedFront = await imageStatistics(page, "#preview-enhanced");
    assert.equal(plainFront.width, 512);
    assert.ok(plainFront.variance > 50, `plain preview variance ${plainFront.variance}`);
    assert.ok(enhancedFront.variance > 50, `enhanced preview variance ${enhancedFront.variance}`);
    await screenshot(page, "bunny-result-front");

    await page.selectOption("#view-select", "top");
    await page.waitForFunction(() => ["plain", "enhanced"].every(
      (k) => document.getElementById(`preview-${k}`).dataset.loaded === "top"));
    const plainTop = await imageStatistics(page, "#preview-plain");
    assert.ok(plainTop.variance > 50);
    assert.notEqual(plainTop.mean, plainFront.mean, "the top view must be another picture");

    const [download] = await Promise.all([
      page.waitForEvent("download"),
      page.click("#download-wrl"),
    ]);
    assert.match(download.suggestedFilename(), /\.wrl$/);
    const wrl = readFileSync(await download.path(), "utf8");
    assert.ok(wrl.startsWith("#VRML V2.0 utf8"), wrl.slice(0, 40));
    const points = wrl.match(/point\s*\[([^\]]*)\]/);
    assert.ok(points, "the VRML has a Coordinate point list");
    const numbers = points[1].split(/[\s,]+/).filter((t) => t !== "").map(Number);
    assert.equal(numbers.length, 3 * report.mesh.vertices);
    assert.ok(numbers.every(Number.isFinite));

    const [download3mf] = await Promise.all([
      page.waitForEvent("download"),
      page.click("#download-3mf"),
    ]);
    assert.match(download3mf.suggestedFilename(), /-result\.3mf$/);
    const zip = readFileSync(await download3mf.path());
    assert.equal(zip.subarray(0, 4).toString("latin1"), "PK\x03\x04", "a 3MF is a ZIP package");
    assert.ok(zip.includes("3D/3dmodel.model"), "the package holds the model part");

    const row = page.locator("#jobs-table tbody tr", { hasText: "stanford-bunny.obj" });
    assert.match(await row.first().textContent(), /done/);

    // A tablet: one column, nothing wider than the screen.
    await page.setViewportSize({ width: 768, height: 1024 });
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - innerWidth);
    assert.ok(overflow <= 0, `page is ${overflow} px wider than a tablet`);
    await screenshot(page, "bunny-result-tablet");
    await page.close();
  });

// spider.mtl names five images besides the mesh (Debian's assimp-testmodels).
const SPIDER = "/usr/share/assimp/models/OBJ";
const SPIDER_FILES = ["spider.obj", "spider.mtl", "SpiderTex.jpg", "wal67ar_small.jpg",
  "wal69ar_small.jpg", "drkwood2.jpg", "engineflare1.jpg"];

test("a textured scan's files dropped together go in one request, and result.zip downloads",
  { skip: existsSync(join(SPIDER, "spider.obj")) ? false : `${SPIDER} is absent (assimp-testmodels)` },
  async () => {
    const page = await context.newPage();
    const uploads = countUploads(page);
    await page.goto(baseUrl);
    const files = SPIDER_FILES.map((name) => [name, readFileSync(join(SPIDER, name)).toString("base64")]);
    await page.dispatchEvent("#drop-zone", "drop", {
      dataTransfer: await page.evaluateHandle((list) => {
        const transfer = new DataTransfer();
        for (const [name, base64] of list) {
          const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
          transfer.items.add(new File([bytes], name));
        }
        return transfer;
      }, files),
    });
    assert.match(await page.textContent("#file-chosen"), /^spider\.obj, spider\.mtl, SpiderTex\.jpg/);
    await page.click("summary");
    await page.fill("#rays-input", "16");
    await page.click("#submit-button");
    await page.locator("#result-panel").waitFor({ state: "visible", timeout: 180_000 });
    assert.equal(uploads.length, 1, "one request for all the files");
    assert.match(uploads[0].headers()["content-type"], /^multipart\/form-data; boundary=/);
    assert.equal(await page.textContent("#result-name"), "spider.obj");
    await page.locator("#download-zip").waitFor({ state: "visible" });
    const [download] = await Promise.all([
      page.waitForEvent("download"),
      page.click("#download-zip"),
    ]);
    assert.match(download.suggestedFilename(), /^spider-result\.zip$/);
    const zip = readFileSync(await download.path());
    assert.equal(zip.subarray(0, 4).toString("latin1"), "PK\x03\x04", "a ZIP");
    // The spider's five images are result_1.png ... result_5.png beside the VRML.
    const names = zip.toString("latin1");
    assert.ok(names.includes("result.wrl"), "the VRML");
    assert.match(names, /result_1\.png/, "its images");
    await screenshot(page, "spider-result");
    // An untextured job has no such link.
    await page.setInputFiles("#file-input", cubePath);
    await page.click("#submit-button");
    await page.locator("#result-name", { hasText: "cube.obj" }).waitFor({ timeout: 120_000 });
    assert.equal(await page.isHidden("#download-zip"), true);
    await page.close();
  });

test("with tokens required the page asks for one and sends it as a Bearer header", async () => {
  const hotFolder = join(temp, "hot-folder");
  mkdirSync(hotFolder);
  const url = await startServer("tokens",
    ["--token", TOKEN, "--printer", `lab-z450=hotfolder:${hotFolder}`]);
  const page = await context.newPage();
  const apiRequests = [];
  page.on("request", (request) => {
    if (new URL(request.url()).pathname.startsWith("/api/")) apiRequests.push(request);
  });
  await page.goto(url);
  await page.locator("#token-panel").waitFor({ state: "visible" });
  await screenshot(page, "token-asked");
  await page.fill("#token-input", "wrong-token-0123456789");
  await page.click("#token-form button");
  await page.waitForFunction(() => /did not accept/.test(document.getElementById("token-message").textContent)
    && !document.getElementById("token-panel").hidden);
  await page.fill("#token-input", TOKEN);
  await page.press("#token-input", "Enter");
  await page.locator("#jobs-error", { hasText: "No jobs yet." }).waitFor();
  assert.equal(await page.evaluate(() => sessionStorage.getItem("countershade.token")), TOKEN);

  // A whole job on the cube: upload, event stream, previews, all with the header.
  await page.setInputFiles("#file-input", cubePath);
  await page.fill("#height-input", "30");
  await page.click("summary");
  await page.fill("#rays-input", "16");
  await page.click("#submit-button");
  await page.locator("#result-panel").waitFor({ state: "visible", timeout: 60_000 });
  await page.waitForFunction(() => document.getElementById("preview-enhanced").dataset.loaded === "front");
  const paths = apiRequests.map((r) => new URL(r.url()).pathname);
  assert.ok(paths.some((p) => p.endsWith("/events")), "the page read the event stream");
  assert.ok(paths.some((p) => p.endsWith("/preview.png")), "the page loaded previews");
  for (const request of apiRequests.filter((r) => /\/(events|preview\.png)$/.test(new URL(r.url()).pathname))) {
    assert.equal(request.headers().authorization, `Bearer ${TOKEN}`);
  }
  assert.ok(apiRequests.every((r) => !r.url().includes(TOKEN)), "the token never goes in a URL");

  // Send to printer: the printers come from GET /api/v1/printers; the file reaches the folder.
  await page.locator("#print-box").waitFor({ state: "visible" });
  assert.match(await page.textContent("#printer-select"), /^lab-z450 \(idle/);
  await page.click("#print-form button");
  await page.locator("#print-status", { hasText: "Queued for lab-z450" }).waitFor();
  await screenshot(page, "token-job-done");
  assert.ok((await printedVrml(hotFolder)).startsWith("#VRML V2.0 utf8"));
  await page.close();
});

test("a full queue and an upload over the limit are said in words", async () => {
  const config = join(temp, "small.json");
  writeFileSync(config, JSON.stringify(
    { queue_capacity: 1, upload_limit_bytes: 1_500_000, retry_after_seconds: 7 }));
  const url = await startServer("small", ["--config", config]);
  const grid = join(temp, "grid.obj");
  writeGridObj(grid, 100);
  const page = await context.newPage();
  await page.goto(url);
  await page.click("summary");
  await page.fill("#rays-input", "65536");
  await page.fill("#height-input", "50");
  try {
    // One job running, one queued: the queue (capacity 1) is full.
    await page.setInputFiles("#file-input", grid);
    await page.click("#submit-button");
    await page.locator("#job-text", { hasText: "%" }).waitFor();
    await page.click("#submit-button");
    await page.locator("#upload-text", { hasText: "uploaded" }).waitFor();
    await page.locator("#job-text", { hasText: "Waiting" }).waitFor();
    await page.click("#submit-button");
    await page.locator("#submit-error", { hasText: "busy" }).waitFor();
    assert.match(await page.textContent("#submit-error"), /Try again in 7 seconds/);
    await screenshot(page, "server-busy");

    if (existsSync(BUNNY)) {  // 2.4 MB, over this server's 1.5 MB
      await page.setInputFiles("#file-input", BUNNY);
      await page.click("#submit-button");
      await page.locator("#file-error", { hasText: "too large" }).waitFor();
      await screenshot(page, "upload-too-large");
    }
  } finally {
    const list = await (await fetch(`${url}/api/v1/jobs`)).json();
    for (const job of list.jobs) await fetch(`${url}/api/v1/jobs/${job.id}`, { method: "DELETE" });
    await page.close();
  }
});

test("Cancel asks for a cancel (POST .../cancel), never a DELETE, and the job stays", async () => {
  const url = await startServer("cancel");
  const grid = join(temp, "cancel-grid.obj");
  writeGridObj(grid, 100);
  const page = await context.newPage();
  const jobRequests = [];
  page.on("request", (request) => {
    if (new URL(request.url()).pathname.startsWith("/api/v1/jobs/")) jobRequests.push(request);
  });
  await page.goto(url);
  await page.click("summary");
  try {
    await page.fill("#rays-input", "65536");
    await page.fill("#height-input", "50");
    await page.setInputFiles("#file-input", grid);
    await page.click("#submit-button");
    await page.locator("#job-text", { hasText: "%" }).waitFor();
    await page.click("#cancel-button");
    await page.locator("#job-error", { hasText: "The job was canceled." }).waitFor();
    const cancels = jobRequests.filter((r) => r.method() === "POST"
      && /^\/api\/v1\/jobs\/[0-9a-f]{32}\/cancel$/.test(new URL(r.url()).pathname));
    assert.equal(cancels.length, 1, "one POST to the cancel route");
    assert.ok(jobRequests.every((r) => r.method() !== "DELETE"), "the page never sends DELETE");
    const canceledId = new URL(cancels[0].url()).pathname.split("/")[4];
    const canceled = await fetch(`${url}/api/v1/jobs/${canceledId}`);
    assert.equal(canceled.status, 200);
    assert.equal((await canceled.json()).state, "canceled");
  } finally {
    await page.close();
  }
});

// Uploads the cube through the API as NAME (16 rays, 30 mm) and waits for it to succeed.
async function finishedCubeJob(url, name) {
  const upload = await fetch(`${url}/api/v1/jobs?filename=${name}`, {
    method: "POST",
    headers: { "Content-Type": "application/octet-stream",
      "X-Countershade-Params": JSON.stringify({ rays: 16, height_mm: 30 }) },
    body: readFileSync(cubePath),
  });
  assert.equal(upload.status, 201);
  const id = (await upload.json()).id;
  for (let state = ""; state !== "succeeded";) {
    state = (await (await fetch(`${url}/api/v1/jobs/${id}`)).json()).state;
    assert.ok(state !== "failed" && state !== "canceled", state);
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
  return id;
}

test("an automatic print the print queue cannot take yet is said in words, then sent",
  async () => {
    const missingFolder = join(temp, "annex-not-mounted");  // offline: spool entries stay pending
    const config = join(temp, "spool.json");
    writeFileSync(config, JSON.stringify(
      { spool_capacity: 1, auto_print_retry_initial_seconds: 1, auto_print_retry_max_seconds: 2 }));
    const url = await startServer("spool",
      ["--config", config, "--printer", `annex=hotfolder:${missingFolder}`]);
    const page = await context.newPage();
    await page.goto(url);
    await page.click("summary");

    // A print by hand fills the one-entry spool.
    const first = await finishedCubeJob(url, "cube.obj");
    const spooled = await fetch(`${url}/api/v1/jobs/${first}/print`, {
      method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ printer: "annex" }),
    });
    assert.equal(spooled.status, 201);
    const blocking = (await spooled.json()).id;

    // A job from the page that prints by itself when done: the result shows, and the print's
    // wait is said in words; once there is room it is sent.
    await page.fill("#rays-input", "16");
    await page.fill("#height-input", "30");
    await page.selectOption("#auto-printer-input", "annex");
    await page.setInputFiles("#file-input", cubePath);
    await page.click("#submit-button");
    await page.locator("#result-panel").waitFor({ state: "visible" });
    await page.locator("#auto-print-status",
      { hasText: "Not sent to annex yet: the print queue is full." }).waitFor();
    assert.match(await page.textContent("#auto-print-status"),
      /The server tries again by itself at .+ \(\d+ tr(y|ies) so far\); nothing to do here\./);
    await screenshot(page, "auto-print-waiting");
    const freed = await fetch(`${url}/api/v1/spool/${blocking}`, { method: "DELETE" });
    assert.equal(freed.status, 200);
    await page.locator("#auto-print-status",
      { hasText: "Sent to the print queue of annex." }).waitFor({ timeout: 10_000 });
    await page.close();
  });

test("Plan one build: ticked done jobs become one build, shown from above and the front, "
  + "timed against one by one, and sent to the printer as one print", async () => {
  const hotFolder = join(temp, "build-hot-folder");
  mkdirSync(hotFolder);
  const url = await startServer("builds", ["--printer", `lab-z450=hotfolder:${hotFolder}`]);
  const ids = [await finishedCubeJob(url, "first-cube.obj"), await finishedCubeJob(url, "second-cube.obj"),
    await finishedCubeJob(url, "third-cube.obj")];
  const page = await context.newPage();
  await page.goto(url);
  await page.locator("#jobs-table tbody tr").nth(2).waitFor();

  // One tick is not a build; two are.
  const plan = page.locator("#plan-build");
  assert.equal(await plan.isDisabled(), true);
  await page.check(`input[data-job-id="${ids[0]}"]`);
  assert.equal(await plan.isDisabled(), true);
  await page.check(`input[data-job-id="${ids[2]}"]`);
  assert.equal(await plan.isDisabled(), false);
  assert.equal(await plan.textContent(), "Plan one build of 2 jobs");
  await plan.click();
  await page.locator("#build-status[data-state=succeeded]").waitFor({ timeout: 60_000 });

  // The words are the server's report: parts, height, and the time of one build (print and
  // drying at the nominal speed) against the parts one by one.
  const builds = (await (await fetch(`${url}/api/v1/builds`)).json()).builds;
  assert.equal(builds.length, 1);
  const build = builds[0];
  assert.deepEqual([...build.jobs].sort(), [ids[0], ids[2]].sort());
  const r = build.report;
  assert.equal(r.parts.length, 2);
  const words = (minutes) => {
    const m = Math.round(minutes);
    return m < 60 ? `${m} min` : `${Math.floor(m / 60)} h ${String(m % 60).padStart(2, "0")} min`;
  };
  const together = words(r.print_minutes.nominal + r.drying_minutes);
  const alone = words(r.one_by_one.print_minutes + r.one_by_one.drying_minutes);
  assert.equal(await page.textContent("#build-status"),
    `2 parts in 1 build of ${Math.round(r.height_mm)} mm: ${together} instead of ${alone}`);
  assert.ok(r.print_minutes.nominal + r.drying_minutes < r.one_by_one.print_minutes + r.one_by_one.drying_minutes,
    "two cubes side by side print faster together than one after the other");
  const details = await page.textContent("#build-details");
  assert.ok(details.includes(`${r.layers} layers of ${r.layer_mm} mm`), details);
  assert.ok(details.includes(`${r.one_by_one.layers} layers`), details);

  // Both pictures load and show something (not a flat image).
  for (const view of ["top", "front"]) {
    await page.waitForFunction((v) => document.getElementById(`build-${v}`).dataset.loaded === v, view);
    const stats = await imageStatistics(page, `#build-${view}`);
    assert.ok(stats.width > 0 && stats.variance > 1, `${view}: ${JSON.stringify(stats)}`);
  }
  await screenshot(page, "build-planned");

  // Send build to printer: one file in the hot folder, holding both parts.
  await page.locator("#build-print-form").waitFor({ state: "visible" });
  await page.click("#build-print-form button");
  await page.locator("#build-print-status", { hasText: "The build is queued for lab-z450" }).waitFor();
  const vrml = await printedVrml(hotFolder);
  assert.ok(vrml.startsWith("#VRML V2.0 utf8"));
  assert.equal((vrml.match(/\bShape\s*\{/g) || []).length, 2, "one Shape per part");

  await page.close();
});

test("a picture of an earlier plan that arrives after a newer plan is shown is dropped", async () => {
  const url = await startServer("stale-pictures", []);
  const ids = [await finishedCubeJob(url, "a-cube.obj"), await finishedCubeJob(url, "b-cube.obj"),
    await finishedCubeJob(url, "c-cube.obj")];
  const page = await context.newPage();
  try {
    // The first plan's front picture is held back until the second plan is on the page.
    let held = null;
    let heldArrived;
    const arrived = new Promise((resolve) => { heldArrived = resolve; });
    await page.route("**/api/v1/builds/*/preview.png?view=front", (route) => {
      if (held === null) {
        held = route;
        heldArrived();
      } else {
        route.continue();
      }
    });
    await page.goto(url);
    await page.locator("#jobs-table tbody tr").nth(2).waitFor();
    await page.check(`input[data-job-id="${ids[0]}"]`);
    await page.check(`input[data-job-id="${ids[1]}"]`);
    await page.click("#plan-build");
    await arrived;
    const first = held.request().url().match(/builds\/([0-9a-f]{32})\//)[1];

    await page.check(`input[data-job-id="${ids[2]}"]`);
    await page.click("#plan-build");
    await page.locator("#build-status", { hasText: "3 parts in 1 build" }).waitFor({ timeout: 60_000 });
    await page.waitForFunction(() => document.getElementById("build-front").dataset.loaded === "front");
    const second = await page.$eval("#build-front", (img) => img.dataset.buildId);
    assert.notEqual(second, first);
    const shownSrc = await page.$eval("#build-front", (img) => img.src);

    // Now the first plan's picture arrives: the page keeps the second plan's.
    const response = page.waitForResponse((r) => r.url().includes(`/builds/${first}/preview.png`));
    await held.continue();
    await (await response).finished();
    await page.evaluate(() => new Promise((resolve) => setTimeout(resolve, 200)));
    assert.equal(await page.$eval("#build-front", (img) => img.dataset.buildId), second);
    assert.equal(await page.$eval("#build-front", (img) => img.src), shownSrc);
    assert.equal(await page.$eval("#build-top", (img) => img.dataset.buildId), second);
    assert.equal(await page.textContent("#build-error"), "");
  } finally {
    await page.close();
  }
});
