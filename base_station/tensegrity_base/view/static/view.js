// Live view of a tensegrity-base run: draws the state the server streams at /events (SSE).
"use strict";
const CAP_COLORS = ["#d92626", "#d92626", "#26992f", "#26992f", "#264dd9", "#264dd9"];
const $ = (id) => document.getElementById(id);
let lastFrame = 0;
window.liveUpdates = 0;  // state messages drawn (the browser test reads the update rate from it)

function fmt(v, digits) { return v === null || v === undefined ? "-" : Number(v).toFixed(digits); }

function worldToCanvas(course, canvas) {
  const b = (course && course.boundary) || { xmin: 0, xmax: 4, ymin: 0, ymax: 2 };
  const pad = 0.1;
  const w = b.xmax - b.xmin + 2 * pad, h = b.ymax - b.ymin + 2 * pad;
  const s = Math.min(canvas.width / w, canvas.height / h);
  return (x, y) => [(x - b.xmin + pad) * s, canvas.height - (y - b.ymin + pad) * s, s];
}

function drawCourse(st) {
  const canvas = $("course"), ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const course = st.course;
  const T = worldToCanvas(course, canvas);
  const scale = T(0, 0)[2];
  if (course && course.boundary) {
    const b = course.boundary, [x0, y0] = T(b.xmin, b.ymax), [x1, y1] = T(b.xmax, b.ymin);
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
  }
  for (const ob of (course && course.obstacles) || []) {
    ctx.fillStyle = "#8c8c8c";
    const [cx, cy] = T(ob.center[0], ob.center[1]);
    if (ob.type === "circle") {
      ctx.beginPath(); ctx.arc(cx, cy, ob.radius * scale, 0, 2 * Math.PI); ctx.fill();
    } else {
      ctx.save(); ctx.translate(cx, cy); ctx.rotate(-(ob.yaw || 0));
      ctx.fillRect(-ob.size[0] * scale / 2, -ob.size[1] * scale / 2, ob.size[0] * scale, ob.size[1] * scale);
      ctx.restore();
    }
  }
  if (course && course.goal) {
    const [gx, gy] = T(course.goal.position[0], course.goal.position[1]);
    ctx.strokeStyle = "#1a8f2e"; ctx.setLineDash([6, 4]); ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(gx, gy, (course.goal.tolerance || 0.33) * scale, 0, 2 * Math.PI); ctx.stroke();
    ctx.setLineDash([]); ctx.fillStyle = "#1a8f2e"; ctx.fillRect(gx - 4, gy - 4, 8, 8);
  }
  const line = (pts, color, width) => {
    if (!pts || pts.length < 2) return;
    ctx.strokeStyle = color; ctx.lineWidth = width; ctx.beginPath();
    pts.forEach((p, i) => { const [x, y] = T(p[0], p[1]); if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y); });
    ctx.stroke();
  };
  if (st.plan) line(st.plan.poses, st.plan.success ? "#1f77b4" : "#e07b00", 2);
  line(st.trail, "#d62728", 1.5);
  if (st.pose) {
    const caps = st.pose.endcaps;
    if (caps) {
      ctx.strokeStyle = "#555"; ctx.lineWidth = 3;
      for (let k = 0; k < 3; k++) {
        const [ax, ay] = T(caps[2 * k][0], caps[2 * k][1]), [bx, by] = T(caps[2 * k + 1][0], caps[2 * k + 1][1]);
        ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(bx, by); ctx.stroke();
      }
      caps.forEach((c, i) => {
        const [x, y] = T(c[0], c[1]);
        ctx.fillStyle = CAP_COLORS[i]; ctx.beginPath(); ctx.arc(x, y, 5, 0, 2 * Math.PI); ctx.fill();
      });
    }
    if (st.pose.truth) {  // the SIL plant's true pose (the twin only): a hollow circle
      const [tx, ty] = T(st.pose.truth[0], st.pose.truth[1]);
      ctx.strokeStyle = "#000"; ctx.lineWidth = 1; ctx.beginPath(); ctx.arc(tx, ty, 8, 0, 2 * Math.PI); ctx.stroke();
    }
    const [px, py] = T(st.pose.pose[0], st.pose.pose[1]), h = st.pose.pose[2];
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.beginPath(); ctx.moveTo(px, py);
    ctx.lineTo(px + 25 * Math.cos(h), py - 25 * Math.sin(h)); ctx.stroke();
  }
}

function drawStruts(st) {
  const body = $("struts").querySelector("tbody");
  body.innerHTML = "";
  for (const s of st.struts) {
    const tr = document.createElement("tr");
    tr.id = "strut-" + s.strut;
    const faults = (s.faults || []).join(" ") || "-";
    const cells = [s.strut, s.state || "-", s.age_s === null || s.age_s === undefined ? "-" : fmt(s.age_s * 1000, 0) + " ms",
      s.loss_rate === undefined ? "-" : fmt(s.loss_rate * 100, 1) + " %", faults,
      (s.motor_cmd || []).join(" / ") || "-", s.pack_v === null || s.pack_v === undefined ? "n/a" : fmt(s.pack_v, 2) + " V"];
    cells.forEach((c, i) => {
      const td = document.createElement("td"); td.textContent = c;
      if (i === 4 && faults !== "-") td.className = "fault";
      tr.appendChild(td);
    });
    body.appendChild(tr);
  }
  const list = (id, items) => {
    const ul = $(id); ul.innerHTML = "";
    for (const text of items) { const li = document.createElement("li"); li.textContent = text; ul.appendChild(li); }
  };
  list("faults", st.faults.slice().reverse().map((f) => `${fmt(f.t, 2)} s  strut ${f.strut}: ${f.cause}`));
  list("events", st.events.slice().reverse());
}

function drawCamera(st) {
  const f = st.frame;
  if (!f || f.n === lastFrame) return;
  lastFrame = f.n;
  const img = $("camera");
  img.onload = () => {
    const c = $("caps"), ctx = c.getContext("2d");
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    ctx.clearRect(0, 0, c.width, c.height);
    (f.caps_px || []).forEach((p, i) => {
      ctx.strokeStyle = CAP_COLORS[i] || "#ff0"; ctx.lineWidth = 3;
      ctx.beginPath(); ctx.arc(p[0], p[1], 9, 0, 2 * Math.PI); ctx.stroke();
    });
  };
  img.src = "/frame.jpg?n=" + f.n;
  $("frame-info").textContent = `frame ${f.n} at ${fmt(f.t, 2)} s, camera ${f.camera}, ` +
    (f.valid ? `${(f.caps_px || []).length} caps detected` : "no pose");
}

function update(st) {
  drawCourse(st);
  drawStruts(st);
  drawCamera(st);
  if (st.pose) {
    const p = st.pose.pose;
    $("pose").textContent = `(${fmt(p[0], 3)}, ${fmt(p[1], 3)}, ${fmt(p[2] * 180 / Math.PI, 1)} deg)`;
    $("face").textContent = st.pose.face || "-";
    if (st.course && st.course.goal) {
      const g = st.course.goal.position;
      $("to-goal").textContent = fmt(Math.hypot(p[0] - g[0], p[1] - g[1]), 2) + " m";
    }
  }
  $("primitives").textContent = st.primitives;
  if (st.plan) $("plan").textContent = `${st.plan.primitives.length} primitives, ${fmt((st.plan.time_s || 0) * 1000, 0)} ms`;
  $("status").textContent = st.end ? `${st.end.success ? "SUCCESS" : "FAILURE"}: ${st.end.reason}`
    : `${(st.start && st.start.mode) || "?"} loop, robot ${(st.start && st.start.robot) || "?"}, running`;
  document.body.dataset.version = st.version;
  window.liveUpdates += 1;
}

function connect() {
  const es = new EventSource("/events");
  let ended = false;
  es.onopen = () => { $("link").textContent = "live"; $("link").className = "badge live"; };
  es.onerror = () => {
    if (ended) {  // the run is over and its server gone: keep its last picture
      es.close();
      $("link").textContent = "run over"; $("link").className = "badge";
    } else {
      $("link").textContent = "disconnected (retrying)"; $("link").className = "badge down";
    }
  };
  es.onmessage = (ev) => { const st = JSON.parse(ev.data); ended = Boolean(st.end); update(st); };
}
connect();
