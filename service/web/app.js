// lumiere's page: the preview with its tags, a capture and its progress, the
// result, earlier captures and the scene. It talks only to this service's
// API (docs/api.md); no network beyond it.
"use strict";

const $ = (id) => document.getElementById(id);

async function api(path, options = {}) {
  const response = await fetch(path, { credentials: "same-origin", ...options });
  if (response.status === 401) {
    showLogin();
    throw new Error("a token is needed");
  }
  const text = await response.text();
  const body = text && response.headers.get("Content-Type")?.startsWith("application/json") ? JSON.parse(text) : text;
  if (!response.ok) throw new Error((body && body.error) || `${response.status} ${response.statusText}`);
  return body;
}

function showLogin() {
  $("login").hidden = false;
  $("app").hidden = true;
}

// --- the preview and its tags ---------------------------------------------

let lastSequence = 0;
let frameTimes = [];

function drawTags(tags) {
  const canvas = $("overlay");
  const [width, height] = tags.size;
  canvas.width = width;
  canvas.height = height;
  const g = canvas.getContext("2d");
  g.clearRect(0, 0, width, height);
  g.lineWidth = Math.max(2, width / 320);
  g.font = `${Math.max(12, width / 40)}px system-ui, sans-serif`;
  for (const tag of tags.tags) {
    g.strokeStyle = tag.known ? "#2ee27a" : "#ffb000";
    g.fillStyle = g.strokeStyle;
    g.beginPath();
    tag.corners.forEach(([x, y], i) => (i ? g.lineTo(x + 0.5, y + 0.5) : g.moveTo(x + 0.5, y + 0.5)));
    g.closePath();
    g.stroke();
    const [cx, cy] = tag.corners.reduce(([a, b], [x, y]) => [a + x / 4, b + y / 4], [0, 0]);
    g.fillText(String(tag.id), cx, cy);
    if (tag.projected) {
      // Where the scene's tags.json puts it under the registered pose.
      g.save();
      g.strokeStyle = "#3aa0ff";
      g.setLineDash([4, 3]);
      g.beginPath();
      tag.projected.forEach(([x, y], i) => (i ? g.lineTo(x + 0.5, y + 0.5) : g.moveTo(x + 0.5, y + 0.5)));
      g.closePath();
      g.stroke();
      g.restore();
    }
  }
}

async function pollTags() {
  try {
    const tags = await api("/api/tags");
    if (tags.sequence !== lastSequence) {
      lastSequence = tags.sequence;
      drawTags(tags);
      const verdict = $("verdict");
      verdict.textContent = tags.verdict.line;
      verdict.className = "verdict " + (tags.verdict.ok ? "ok" : "bad");
      $("detect-ms").textContent = tags.detect_ms.toFixed(1);
      const now = performance.now();
      frameTimes.push({ now, sequence: tags.sequence });
      frameTimes = frameTimes.filter((f) => now - f.now < 3000);
      if (frameTimes.length > 1) {
        const first = frameTimes[0];
        $("fps").textContent = (((tags.sequence - first.sequence) * 1000) / (now - first.now)).toFixed(1);
      }
    }
  } catch (e) {
    $("verdict").textContent = "no preview: " + e.message;
    $("verdict").className = "verdict bad";
  }
  setTimeout(pollTags, 250);
}

// --- a capture and its progress -------------------------------------------

let events = null;

function numberOrNull(id) {
  const v = $(id).value.trim();
  return v === "" ? null : Number(v);
}

function captureOptions() {
  const options = {};
  for (const [key, id] of [["exposure_us", "exposure"], ["gain", "gain"], ["frames", "frames"], ["budget", "budget"]]) {
    const v = numberOrNull(id);
    if (v !== null) options[key] = v;
  }
  const bracket = $("bracket").value.trim();
  if (bracket) options.bracket = bracket.split(",").map(Number);
  return options;
}

function showJob(record) {
  $("job").hidden = false;
  $("job-id").textContent = record.id;
  $("job-state").textContent = record.state;
  $("job-stage").textContent = record.stage ? `· ${record.stage}` : "";
  $("job-progress").value = record.fraction || 0;
  $("job-error").textContent = record.error || "";
  const running = !["done", "failed", "cancelled", "interrupted"].includes(record.state);
  $("cancel-button").hidden = !running;
  $("capture-button").disabled = running;
  if (!running) {
    if (events) events.close();
    events = null;
    refreshCaptures();
    if (record.state === "done") showResult(record.id);
  }
}

function follow(id) {
  if (events) events.close();
  events = new EventSource(`/api/captures/${id}/events`);
  events.addEventListener("state", (e) => showJob(JSON.parse(e.data)));
  events.onerror = () => {
    // The stream ends with the job; a broken one is read once more by polling.
    if (events) events.close();
    events = null;
    api(`/api/captures/${id}`).then(showJob).catch(() => {});
  };
}

async function startCapture(event) {
  event.preventDefault();
  $("job-error").textContent = "";
  try {
    const { id } = await api("/api/captures", {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify(captureOptions()),
    });
    showJob({ id, state: "queued", stage: "", fraction: 0 });
    follow(id);
  } catch (e) {
    $("job").hidden = false;
    $("job-error").textContent = e.message;
  }
}

// --- results --------------------------------------------------------------

function srgb(linear) {
  const v = Math.min(1, Math.max(0, linear));
  return Math.round(255 * (v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055));
}

function cell(row, content) {
  const td = document.createElement("td");
  if (content instanceof Node) td.appendChild(content);
  else td.textContent = content;
  row.appendChild(td);
  return td;
}

async function showResult(id) {
  const files = `/api/captures/${id}/files`;
  const materials = await api(`${files}/materials.json`);
  $("result").hidden = false;
  $("result-id").textContent = id;
  const view = document.querySelector("input[name=view]:checked").value;
  $("result-image").src = `${files}/${view}`;
  const body = $("materials").querySelector("tbody");
  body.replaceChildren();
  for (const [name, object] of Object.entries(materials.objects)) {
    const row = document.createElement("tr");
    const swatch = document.createElement("span");
    swatch.className = "swatch";
    if (Array.isArray(object.rd)) swatch.style.background = `rgb(${object.rd.map(srgb).join(",")})`;
    cell(row, swatch);
    cell(row, name);
    cell(row, object.model || "");
    cell(row, Array.isArray(object.rd) ? object.rd.map((v) => v.toFixed(3)).join(" ") : "");
    cell(row, object.reliable === false ? "no" : "yes").title = object.why || "";
    body.appendChild(row);
  }
  $("dl-materials").href = `${files}/materials.json`;
  $("dl-gltf").href = `/api/captures/${id}/export?format=gltf`;
  $("dl-glb").href = `/api/captures/${id}/export?format=glb`;
  $("dl-obj").href = `/api/captures/${id}/export?format=obj`;
  $("dl-maps").href = `/api/captures/${id}/export?format=maps`;
  $("dl-report").href = `${files}/report.html`;
  $("report").src = `${files}/report.html`;
}

async function refreshCaptures() {
  try {
    const { captures } = await api("/api/captures");
    const body = $("captures").querySelector("tbody");
    body.replaceChildren();
    for (const c of captures) {
      const row = document.createElement("tr");
      cell(row, c.id);
      cell(row, c.state).title = c.error || "";
      cell(row, c.objects ?? "");
      const actions = document.createElement("span");
      if (c.state === "done") {
        const open = document.createElement("button");
        open.textContent = "open";
        open.className = "quiet";
        open.onclick = () => showResult(c.id);
        actions.appendChild(open);
      }
      const remove = document.createElement("button");
      remove.textContent = "delete";
      remove.className = "quiet";
      remove.onclick = async () => {
        try {
          await api(`/api/captures/${c.id}`, { method: "DELETE" });
        } catch (e) {
          alert(e.message);
        }
        refreshCaptures();
      };
      actions.appendChild(remove);
      cell(row, actions);
      body.appendChild(row);
    }
  } catch (e) {
    /* shown by the status line */
  }
}

// --- calibration ----------------------------------------------------------

function showViews(count) {
  $("view-count").textContent = `${count} view${count === 1 ? "" : "s"}`;
}

async function refreshCalibration() {
  try {
    const c = await api("/api/calibration");
    showViews(c.views.length);
  } catch (e) {
    /* shown by the status line */
  }
}

async function takeView() {
  $("calibration-error").textContent = "";
  try {
    const v = await api("/api/calibration/views", { method: "POST" });
    showViews(v.views);
  } catch (e) {
    $("calibration-error").textContent = e.message;
  }
}

async function clearViews() {
  await api("/api/calibration/views", { method: "DELETE" }).catch((e) => ($("calibration-error").textContent = e.message));
  $("apply-calibration").hidden = true;
  $("calibration-result").textContent = "";
  refreshCalibration();
}

async function calibrate(event) {
  event.preventDefault();
  $("calibration-error").textContent = "";
  $("calibration-result").textContent = "calibrating…";
  const target = { [$("target").value]: $("target-size").value.trim() };
  const size = Number($("target-square").value);
  if ($("target").value === "chessboard") target.square = size;
  else Object.assign(target, { tag_size: size, spacing: Number($("target-spacing").value) });
  try {
    const { camera, summary } = await api("/api/calibration", {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify(target),
    });
    $("calibration-result").textContent =
      `fx ${camera.fx.toFixed(1)}, fy ${camera.fy.toFixed(1)}, centre (${camera.cx.toFixed(1)}, ${camera.cy.toFixed(1)}), ` +
      `RMS ${Number(summary.rms_px).toFixed(3)} px over ${summary.used_views ?? "?"} views`;
    $("apply-calibration").hidden = false;
  } catch (e) {
    $("calibration-result").textContent = "";
    $("calibration-error").textContent = e.message;
  }
}

async function applyCalibration() {
  try {
    const { version } = await api("/api/calibration/apply", { method: "POST" });
    $("scene-line").textContent = `version ${version} (calibrated) in use`;
    $("apply-calibration").hidden = true;
  } catch (e) {
    $("calibration-error").textContent = e.message;
  }
}

// --- status, scene, login -------------------------------------------------

async function refreshStatus() {
  try {
    const s = await api("/api/status");
    $("status-line").textContent =
      `${s.version} · ${s.source} · scene version ${s.scene_version} · ${s.busy ? "capturing " + s.running : "idle"}`;
    $("controls").hidden = s.controls.length === 0;
    $("scene-line").textContent = s.scene_version ? `version ${s.scene_version} in use` : "no scene yet";
    return s;
  } catch (e) {
    $("status-line").textContent = e.message;
    return null;
  }
}

async function uploadScene(event) {
  event.preventDefault();
  $("scene-error").textContent = "";
  const file = $("scene-zip").files[0];
  if (!file) return;
  try {
    const { version } = await api("/api/scene", { method: "PUT", headers: { "Content-Type": "application/zip" }, body: file });
    $("scene-line").textContent = `version ${version} uploaded and in use`;
  } catch (e) {
    $("scene-error").textContent = e.message;
  }
}

async function login(event) {
  event.preventDefault();
  try {
    await api("/api/session", {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ token: $("token").value }),
    });
    location.reload();
  } catch (e) {
    $("login-error").textContent = e.message;
  }
}

async function start() {
  $("login-form").addEventListener("submit", login);
  const status = await refreshStatus();
  if (!status) return;
  $("app").hidden = false;
  $("preview").src = "/api/preview.mjpg";
  $("capture-form").addEventListener("submit", startCapture);
  $("cancel-button").addEventListener("click", () => {
    const id = $("job-id").textContent;
    api(`/api/captures/${id}/cancel`, { method: "POST" }).catch((e) => ($("job-error").textContent = e.message));
  });
  $("scene-form").addEventListener("submit", uploadScene);
  $("take-view").addEventListener("click", takeView);
  $("clear-views").addEventListener("click", clearViews);
  $("calibration-form").addEventListener("submit", calibrate);
  $("apply-calibration").addEventListener("click", applyCalibration);
  refreshCalibration();
  for (const radio of document.querySelectorAll("input[name=view]"))
    radio.addEventListener("change", () => {
      const id = $("result-id").textContent;
      if (id) $("result-image").src = `/api/captures/${id}/files/${radio.value}`;
    });
  if (status.running) {
    showJob({ id: status.running, state: "running", stage: "", fraction: 0 });
    follow(status.running);
  }
  pollTags();
  refreshCaptures();
  setInterval(refreshStatus, 5000);
}

start();
