// ltlabs view: the run's scene, timeline, plan, automata and time series, all from the inline
// data (no request of any kind). Orthographic 3-D on Canvas 2D: an ellipsoid with shape matrix
// A = R diag(s^2) R^T projects onto the view plane spanned by u, v as the ellipse of
// [[u'Au, u'Av], [v'Au, v'Av]] (its shadow), drawn back to front by the depth of its centre.
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("data").textContent);
  const $ = (id) => document.getElementById(id);
  function f32(b64) {
    const s = atob(b64);
    const u = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
    return new Float32Array(u.buffer);
  }
  const S = D.samples, N = D.agents.length, L = D.link_agent.length;
  const T = D.t, C = f32(D.centers), A = f32(D.shapes);
  const GOALS = (D.goals || []).map((g) => (g ? { c: f32(g.centers), a: f32(g.shapes) } : null));
  // URDF visual meshes: vertices in their link's ellipsoid frame, placed per sample by the
  // link's centre (C) and rotation (ROT, for the links in D.mesh_links)
  function u16(b64) {
    const s = atob(b64);
    const u = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
    return new Uint16Array(u.buffer);
  }
  const MESHES = (D.meshes || []).map((m) => ({ link: m.link, v: f32(m.v), f: u16(m.f), color: m.color }));
  const ML = (D.mesh_links || []).length;
  const ROT = ML ? f32(D.rotations) : new Float32Array(0);
  const meshSlot = new Map((D.mesh_links || []).map((l, i) => [l, i]));
  let showMeshes = MESHES.length > 0;
  const SER = {};
  for (const k in D.series) SER[k] = f32(D.series[k]);
  let k = 0; // current sample
  let playing = false;

  // ---------------------------------------------------------------- header
  $("mission").textContent = D.mission;
  const st = $("status");
  st.textContent = "execution: " + D.status;
  st.className = D.status === "ok" ? "ok" : "bad";
  const vd = $("verdict");
  vd.dataset.status = D.verification.status;
  vd.textContent = "verification (Spot): " + D.verification.status;
  vd.className = D.verification.status === "satisfied" ? "ok" : D.verification.status === "violated" ? "bad" : "meh";
  vd.title = D.verification.text;
  $("samples").textContent = S + " of " + D.samples_total + " trace samples shown";
  if (D.cost !== null && D.cost !== undefined) $("cost").textContent = "cost " + Number(D.cost).toFixed(3);
  const legend = $("legend");
  D.agents.forEach((a) => {
    const s = document.createElement("span");
    s.innerHTML = '<i style="background:' + a.color + '"></i>';
    s.appendChild(document.createTextNode(a.name));
    legend.appendChild(s);
  });
  const note = document.createElement("span");
  note.className = "hint";
  note.textContent = "dotted: the round's goals (first attempt), else dashed: its end; lines: base paths";
  legend.appendChild(note);

  // ---------------------------------------------------------------- plan table
  const planAgents = D.plan_agents;
  const thead = $("plan").tHead, tbody = $("plan").tBodies[0];
  thead.innerHTML = "<tr><th>round</th><th>phase</th>" + planAgents.map((a) => "<th></th>").join("") + "</tr>";
  planAgents.forEach((a, i) => (thead.rows[0].cells[2 + i].textContent = a));
  D.plan_rows.forEach((r) => {
    const tr = tbody.insertRow();
    tr.dataset.row = r.index;
    tr.insertCell().textContent = r.index;
    tr.insertCell().textContent = r.phase;
    planAgents.forEach((a) => (tr.insertCell().textContent = r.cells[a] || ""));
  });

  // ---------------------------------------------------------------- automata
  const autoBox = $("automata");
  D.automata.forEach((au) => {
    const div = document.createElement("div");
    div.className = "auto";
    const h = document.createElement("div");
    h.innerHTML = "<b></b> <span class='f'></span>";
    h.firstChild.textContent = au.subject;
    h.lastChild.textContent = au.formula;
    div.appendChild(h);
    if (au.svg) {
      const holder = document.createElement("div");
      holder.innerHTML = au.svg; // drawn by ltlabs.report.automata (escaped there)
      div.appendChild(holder);
    } else {
      const p = document.createElement("div");
      p.className = "note";
      p.textContent = au.note;
      div.appendChild(p);
    }
    // the product T_i ⊗ B_i (grid: a column per region, a row per Büchi state)
    if (au.product_svg || au.product_note) {
      const ph = document.createElement("div");
      ph.className = "note";
      ph.textContent = au.product_svg
        ? "product T_" + au.subject + " ⊗ B_" + au.subject + " (" + au.product_size[0] + " states, " + au.product_size[1] + " edges; column: region, row: Büchi state)"
        : au.product_note;
      div.appendChild(ph);
    }
    if (au.product_svg) {
      const holder = document.createElement("div");
      holder.className = "product";
      holder.innerHTML = au.product_svg; // drawn by ltlabs.report.automata (escaped there)
      div.appendChild(holder);
      au.productEl = holder;
    }
    autoBox.appendChild(div);
  });
  if (!D.automata.length) autoBox.textContent = "no task";

  // ---------------------------------------------------------------- camera
  const cv = $("scene"), g = cv.getContext("2d");
  const cam = { yaw: D.dim === 3 ? -0.9 : -Math.PI / 2, pitch: D.dim === 3 ? 0.45 : Math.PI / 2, zoom: 1, px: 0, py: 0 };
  function basis() {
    const cy = Math.cos(cam.yaw), sy = Math.sin(cam.yaw), cp = Math.cos(cam.pitch), sp = Math.sin(cam.pitch);
    return { u: [-sy, cy, 0], v: [-sp * cy, -sp * sy, cp], w: [cp * cy, cp * sy, sp] };
  }
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  function quad(M, a, b) {
    // a' M b, M given as xx yy zz xy xz yz
    return a[0] * (M[0] * b[0] + M[3] * b[1] + M[4] * b[2]) +
      a[1] * (M[3] * b[0] + M[1] * b[1] + M[5] * b[2]) +
      a[2] * (M[4] * b[0] + M[5] * b[1] + M[2] * b[2]);
  }
  function ellipse2(M, B) {
    const a = quad(M, B.u, B.u), b = quad(M, B.u, B.v), c = quad(M, B.v, B.v);
    const m = 0.5 * (a + c), d = Math.sqrt(0.25 * (a - c) * (a - c) + b * b);
    return [Math.sqrt(Math.max(m + d, 0)), Math.sqrt(Math.max(m - d, 0)), 0.5 * Math.atan2(2 * b, a - c)];
  }
  function shade(hex, f) {
    const n = parseInt(hex.slice(1), 16);
    const ch = [(n >> 16) & 255, (n >> 8) & 255, n & 255].map((x) => Math.round(f > 0 ? x + (255 - x) * f : x * (1 + f)));
    return "rgb(" + ch.join(",") + ")";
  }

  // the default view fits what moves and the regions (a 1.3 m arm in a 24 m workspace is a few
  // pixels otherwise); the "workspace" view shows the whole workspace ball
  const fit = (function () {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    const add = (p, r) => { for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], p[i] - r); hi[i] = Math.max(hi[i], p[i] + r); } };
    D.regions.forEach((reg) => add(reg.c, reg.r));
    for (let j = 0; j < S * L; j++) {
      const r = Math.sqrt(Math.max(A[j * 6], A[j * 6 + 1], A[j * 6 + 2]));
      add([C[j * 3], C[j * 3 + 1], C[j * 3 + 2]], r);
    }
    if (!Number.isFinite(lo[0])) return { c: [0, 0, 0], r: D.r0 };
    const c = [0, 1, 2].map((i) => 0.5 * (lo[i] + hi[i]));
    const r = 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    return { c, r: Math.min(Math.max(r, 1e-3), D.r0) };
  })();
  let view = { c: fit.c, r: fit.r };
  // the "robots" view: the links at the current sample (a close look at the arms and meshes)
  function fitNow() {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let l = 0; l < L; l++) {
      const j = k * L + l, r = Math.sqrt(Math.max(A[j * 6], A[j * 6 + 1], A[j * 6 + 2]));
      for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], C[j * 3 + i] - r); hi[i] = Math.max(hi[i], C[j * 3 + i] + r); }
    }
    if (!Number.isFinite(lo[0])) return { c: fit.c, r: fit.r };
    const c = [0, 1, 2].map((i) => 0.5 * (lo[i] + hi[i]));
    return { c, r: Math.max(0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]), 1e-3) };
  }
  function fitScale(W, H) {
    return (0.46 * Math.min(W, H)) / (1.05 * view.r) * cam.zoom;
  }

  function drawScene() {
    const W = cv.width, H = cv.height, B = basis(), s = fitScale(W, H);
    const cu = dot(view.c, B.u), cv2 = dot(view.c, B.v);
    const X = (p) => W / 2 + s * (dot(p, B.u) - cu - cam.px);
    const Y = (p) => H / 2 - s * (dot(p, B.v) - cv2 - cam.py);
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.fillStyle = "#fff";
    g.fillRect(0, 0, W, H);
    // workspace: its boundary ball's outline and its circle on the floor z = 0
    g.strokeStyle = "#333";
    g.lineWidth = 1.2;
    g.beginPath();
    const o = [0, 0, 0];
    const fl = ellipse2([D.r0 * D.r0, D.r0 * D.r0, 0, 0, 0, 0], B);
    g.ellipse(X(o), Y(o), Math.max(fl[0] * s, 0.5), Math.max(fl[1] * s, 0.5), -fl[2], 0, 2 * Math.PI);
    g.stroke();
    if (D.dim === 3) {
      g.setLineDash([4, 4]);
      g.strokeStyle = "#999";
      g.beginPath();
      g.arc(X(o), Y(o), D.r0 * s, 0, 2 * Math.PI);
      g.stroke();
      g.setLineDash([]);
      // axes
      [[1, 0, 0, "x"], [0, 1, 0, "y"], [0, 0, 1, "z"]].forEach((ax) => {
        const e = [ax[0] * 0.15 * D.r0, ax[1] * 0.15 * D.r0, ax[2] * 0.15 * D.r0];
        g.strokeStyle = "#aaa";
        g.beginPath(); g.moveTo(X(o), Y(o)); g.lineTo(X(e), Y(e)); g.stroke();
        g.fillStyle = "#888"; g.font = "11px sans-serif"; g.fillText(ax[3], X(e) + 2, Y(e) - 2);
      });
    }
    // base paths: the whole run faint, the current round so far bold
    const r = D.round[k];
    D.agents.forEach((a) => {
      g.strokeStyle = shade(a.color, 0.6);
      g.lineWidth = 1;
      g.beginPath();
      for (let j = 0; j < S; j++) {
        const q = C.subarray((j * L + a.base) * 3, (j * L + a.base) * 3 + 3);
        if (j === 0 || D.round[j] !== D.round[j - 1]) g.moveTo(X(q), Y(q)); else g.lineTo(X(q), Y(q));
      }
      g.stroke();
      g.strokeStyle = a.color;
      g.lineWidth = 2;
      g.beginPath();
      let j0 = k;
      while (j0 > 0 && D.round[j0 - 1] === r) j0--;
      for (let j = j0; j <= k; j++) {
        const q = C.subarray((j * L + a.base) * 3, (j * L + a.base) * 3 + 3);
        if (j === j0) g.moveTo(X(q), Y(q)); else g.lineTo(X(q), Y(q));
      }
      g.stroke();
    });
    // depth-sorted items: regions (translucent balls), links now, links at the round's end
    const items = [];
    D.regions.forEach((reg) => items.push({ d: dot(reg.c, B.w), kind: 0, reg }));
    const end = r >= 0 && r < D.rounds.length ? D.rounds[r].end : -1;
    const goal = r >= 0 && r < GOALS.length ? GOALS[r] : null;
    const meshed = showMeshes ? meshSlot : null;
    if (meshed) meshTriangles(B, X, Y);
    triNext = meshed ? 0 : NT;
    for (let l = 0; l < L; l++) {
      const c = C.subarray((k * L + l) * 3, (k * L + l) * 3 + 3);
      if (!meshed || !meshed.has(l)) items.push({ d: dot(c, B.w), kind: 1, l, j: k });
      if (goal) {
        // the goal configuration of the round's first attempt (dotted)
        items.push({ d: dot(goal.c.subarray(l * 3, l * 3 + 3), B.w), kind: 3, l });
      } else if (end >= 0 && end !== k) {
        const ce = C.subarray((end * L + l) * 3, (end * L + l) * 3 + 3);
        items.push({ d: dot(ce, B.w), kind: 2, l, j: end });
      }
    }
    items.sort((p, q) => p.d - q.d);
    for (const it of items) {
      drawTrianglesUpTo(it.d); // the meshes' triangles behind this item
      if (it.kind === 0) {
        const reg = it.reg, x = X(reg.c), y = Y(reg.c), rr = reg.r * s;
        const gr = g.createRadialGradient(x - 0.3 * rr, y - 0.3 * rr, 0, x, y, rr);
        gr.addColorStop(0, "rgba(120,160,220,0.10)");
        gr.addColorStop(1, "rgba(60,100,170,0.28)");
        g.fillStyle = gr;
        g.strokeStyle = "rgba(50,80,140,0.7)";
        g.lineWidth = 1;
        g.beginPath(); g.arc(x, y, rr, 0, 2 * Math.PI); g.fill(); g.stroke();
      } else {
        const a = D.agents[D.link_agent[it.l]];
        let c, M;
        if (it.kind === 3) {
          c = goal.c.subarray(it.l * 3, it.l * 3 + 3);
          M = goal.a.subarray(it.l * 6, it.l * 6 + 6);
        } else {
          const base = it.j * L + it.l;
          c = C.subarray(base * 3, base * 3 + 3);
          M = A.subarray(base * 6, base * 6 + 6);
        }
        const e = ellipse2(M, B), x = X(c), y = Y(c);
        const rx = Math.max(e[0] * s, 0.8), ry = Math.max(e[1] * s, 0.8);
        g.beginPath();
        g.ellipse(x, y, rx, ry, -e[2], 0, 2 * Math.PI);
        if (it.kind === 1) {
          const gr = g.createRadialGradient(x - 0.35 * rx, y - 0.35 * ry, 0, x, y, Math.max(rx, ry));
          gr.addColorStop(0, shade(a.color, 0.55));
          gr.addColorStop(1, shade(a.color, -0.25));
          g.fillStyle = gr;
          g.globalAlpha = 0.92;
          g.fill();
          g.globalAlpha = 1;
          g.strokeStyle = shade(a.color, -0.4);
          g.lineWidth = 0.8;
          g.stroke();
        } else {
          g.setLineDash(it.kind === 3 ? [1.5, 2.5] : [4, 3]);
          g.strokeStyle = a.color;
          g.lineWidth = it.kind === 3 ? 1.4 : 1;
          g.stroke();
          g.setLineDash([]);
        }
      }
    }
    drawTrianglesUpTo(Infinity);
    // labels on top
    g.font = "12px sans-serif";
    g.textAlign = "center";
    D.regions.forEach((reg) => {
      const x = X(reg.c), y = Y(reg.c) - reg.r * s - 4;
      const text = reg.name + (reg.labels.length && !(reg.labels.length === 1 && reg.labels[0] === reg.name) ? " {" + reg.labels.join(",") + "}" : "");
      g.fillStyle = "rgba(255,255,255,0.8)";
      const w = g.measureText(text).width;
      g.fillRect(x - w / 2 - 2, y - 11, w + 4, 14);
      g.fillStyle = "#1d3b6e";
      g.fillText(text, x, y);
    });
    D.agents.forEach((a) => {
      const q = C.subarray((k * L + a.base) * 3, (k * L + a.base) * 3 + 3);
      g.fillStyle = "#000";
      g.font = "bold 11px sans-serif";
      g.fillText(a.name, X(q), Y(q) + 4);
    });
    g.textAlign = "left";
    g.fillStyle = "#333";
    g.font = "12px monospace";
    const rec = D.rounds[r];
    g.fillText((rec ? "round " + rec.index + " (" + rec.phase + ")" : "") + "  t = " + T[k].toFixed(2) + " s", 8, 16);
  }

  // the meshes' triangles at sample k, flat-shaded (Lambert on the face normal, light from the
  // viewer and above, 12 shade levels so that fill styles are cached and runs of triangles of
  // one style are filled as one path), sorted by their centroid's depth in typed arrays
  const meshColors = MESHES.map((m) => {
    const n = parseInt(m.color.slice(1), 16), a = parseInt(D.agents[D.link_agent[m.link]].color.slice(1), 16);
    return [16, 8, 0].map((sh) => 0.5 * ((n >> sh) & 255) + 0.5 * ((a >> sh) & 255));
  });
  const LEVELS = 12;
  const fills = MESHES.map((m, mi) => Array.from({ length: LEVELS }, (_, i) => {
    const f = 0.35 + 0.65 * i / (LEVELS - 1), c = meshColors[mi];
    return "rgb(" + Math.round(c[0] * f) + "," + Math.round(c[1] * f) + "," + Math.round(c[2] * f) + ")";
  }));
  const NT = MESHES.reduce((s, m) => s + m.f.length / 3, 0);
  const triXY = new Float32Array(NT * 6), triD = new Float32Array(NT), triStyle = new Uint16Array(NT);
  const triMesh = new Uint16Array(NT), triOrder = new Uint32Array(NT);
  const styleOf = (mi, lev) => fills[mi][lev];
  function meshTriangles(B, X, Y) {
    const light = [B.w[0] + 0.6 * B.v[0], B.w[1] + 0.6 * B.v[1], B.w[2] + 0.6 * B.v[2]];
    const ln = Math.hypot(light[0], light[1], light[2]);
    let t0 = 0;
    MESHES.forEach((m, mi) => {
      const l = m.link, slot = meshSlot.get(l);
      const c = C.subarray((k * L + l) * 3, (k * L + l) * 3 + 3);
      const R = ROT.subarray((k * ML + slot) * 9, (k * ML + slot) * 9 + 9);
      const nv = m.v.length / 3, P = new Float32Array(nv * 3), Q = new Float32Array(nv * 3);
      const p = [0, 0, 0];
      for (let i = 0; i < nv; i++) {
        const x = m.v[3 * i], y = m.v[3 * i + 1], z = m.v[3 * i + 2];
        p[0] = c[0] + R[0] * x + R[1] * y + R[2] * z;
        p[1] = c[1] + R[3] * x + R[4] * y + R[5] * z;
        p[2] = c[2] + R[6] * x + R[7] * y + R[8] * z;
        P[3 * i] = p[0]; P[3 * i + 1] = p[1]; P[3 * i + 2] = p[2];
        Q[3 * i] = X(p); Q[3 * i + 1] = Y(p); Q[3 * i + 2] = dot(p, B.w);
      }
      for (let t = 0; t < m.f.length; t += 3, t0++) {
        const a = 3 * m.f[t], b = 3 * m.f[t + 1], e = 3 * m.f[t + 2];
        const u0 = P[b] - P[a], u1 = P[b + 1] - P[a + 1], u2 = P[b + 2] - P[a + 2];
        const w0 = P[e] - P[a], w1 = P[e + 1] - P[a + 1], w2 = P[e + 2] - P[a + 2];
        const n0 = u1 * w2 - u2 * w1, n1 = u2 * w0 - u0 * w2, n2 = u0 * w1 - u1 * w0;
        const nn = Math.hypot(n0, n1, n2) || 1;
        const f = Math.abs(n0 * light[0] + n1 * light[1] + n2 * light[2]) / (nn * ln);
        triStyle[t0] = Math.min(LEVELS - 1, Math.round(f * (LEVELS - 1)));
        triMesh[t0] = mi;
        triD[t0] = (Q[a + 2] + Q[b + 2] + Q[e + 2]) / 3;
        const o = 6 * t0;
        triXY[o] = Q[a]; triXY[o + 1] = Q[a + 1]; triXY[o + 2] = Q[b];
        triXY[o + 3] = Q[b + 1]; triXY[o + 4] = Q[e]; triXY[o + 5] = Q[e + 1];
      }
    });
    for (let i = 0; i < NT; i++) triOrder[i] = i;
    triOrder.sort((i, j) => triD[i] - triD[j]);
  }
  // draw the sorted triangles with depth in [from, to), runs of one style as one path
  let triNext = 0;
  function drawTrianglesUpTo(depth) {
    let style = null;
    while (triNext < NT && triD[triOrder[triNext]] < depth) {
      const t = triOrder[triNext++], st = styleOf(triMesh[t], triStyle[t]);
      if (st !== style) {
        if (style !== null) { g.fill(); g.stroke(); }
        style = st;
        g.fillStyle = st; g.strokeStyle = st; g.lineWidth = 0.5;
        g.beginPath();
      }
      const o = 6 * t;
      g.moveTo(triXY[o], triXY[o + 1]); g.lineTo(triXY[o + 2], triXY[o + 3]); g.lineTo(triXY[o + 4], triXY[o + 5]); g.closePath();
    }
    if (style !== null) { g.fill(); g.stroke(); }
  }
  const mt = $("meshes");
  if (MESHES.length) {
    const ntri = MESHES.reduce((s, m) => s + m.f.length / 3, 0);
    mt.hidden = false;
    mt.title = "URDF visual meshes (example-robot-data, " + ntri + " triangles after decimation) or the fitted link ellipsoids the controller uses";
    const label = () => (mt.textContent = showMeshes ? "show ellipsoids" : "show meshes");
    label();
    mt.addEventListener("click", () => { showMeshes = !showMeshes; label(); drawScene(); });
  }

  // mouse: orbit, pan, zoom
  let drag = null;
  cv.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, shift: e.shiftKey }; cv.style.cursor = "grabbing"; });
  window.addEventListener("mouseup", () => { drag = null; cv.style.cursor = "grab"; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.shift) {
      const s = fitScale(cv.width, cv.height);
      cam.px -= dx / s; cam.py += dy / s;
    } else {
      cam.yaw -= dx * 0.01;
      cam.pitch = Math.max(-Math.PI / 2, Math.min(Math.PI / 2, cam.pitch + dy * 0.01));
    }
    drawScene();
  });
  cv.addEventListener("wheel", (e) => { e.preventDefault(); cam.zoom *= Math.exp(-e.deltaY * 0.001); drawScene(); }, { passive: false });
  document.querySelectorAll("#views button[data-view]").forEach((b) => b.addEventListener("click", () => {
    const v = b.dataset.view;
    if (v === "top") { cam.yaw = -Math.PI / 2; cam.pitch = Math.PI / 2; }
    else if (v === "side") { cam.yaw = -Math.PI / 2; cam.pitch = 0; }
    else { cam.yaw = -0.9; cam.pitch = 0.45; }
    cam.px = cam.py = 0; cam.zoom = 1;
    view = v === "all" ? { c: [0, 0, 0], r: D.r0 } : v === "robots" ? fitNow() : { c: fit.c, r: fit.r };
    if (v === "all") { cam.yaw = D.dim === 3 ? -0.9 : -Math.PI / 2; cam.pitch = D.dim === 3 ? 0.45 : Math.PI / 2; }
    drawScene();
  }));

  // ---------------------------------------------------------------- timeline
  const t0 = T[0], t1 = T[S - 1] > T[0] ? T[S - 1] : T[0] + 1;
  const tl = $("timeline"), tg = tl.getContext("2d");
  function tx(t, W) { return 8 + (W - 16) * (t - t0) / (t1 - t0); }
  function drawTimeline() {
    const W = (tl.width = tl.clientWidth || 1200), H = tl.height;
    tg.clearRect(0, 0, W, H);
    D.rounds.forEach((rec, i) => {
      tg.fillStyle = i % 2 ? "#eef3fb" : "#f7f7f7";
      tg.fillRect(tx(rec.t0, W), 4, tx(rec.t1, W) - tx(rec.t0, W), 20);
      tg.strokeStyle = "#777";
      tg.beginPath(); tg.moveTo(tx(rec.t0, W), 2); tg.lineTo(tx(rec.t0, W), 26); tg.stroke();
      tg.fillStyle = rec.status === "ok" ? "#333" : "#b00";
      tg.font = "11px sans-serif";
      tg.fillText("r" + rec.index + (rec.status === "ok" ? "" : " " + rec.status), tx(rec.t0, W) + 3, 18);
    });
    D.events.forEach((e) => {
      const x = tx(e.time, W);
      tg.strokeStyle = D.event_colors[e.kind] || "#555";
      tg.lineWidth = 2;
      tg.beginPath(); tg.moveTo(x, 26); tg.lineTo(x, 40); tg.stroke();
      tg.lineWidth = 1;
      tg.fillStyle = tg.strokeStyle;
      tg.font = "10px sans-serif";
      tg.fillText(e.kind, x + 2, 44);
    });
    D.verification.verdicts.forEach((v) => {
      if (v.first_time === null || v.first_time === undefined) return;
      const x = tx(v.first_time, W);
      tg.fillStyle = "#b00";
      tg.beginPath(); tg.moveTo(x, 26); tg.lineTo(x - 5, 36); tg.lineTo(x + 5, 36); tg.fill();
    });
    const x = tx(T[k], W);
    tg.strokeStyle = "#d00";
    tg.lineWidth = 2;
    tg.beginPath(); tg.moveTo(x, 0); tg.lineTo(x, H); tg.stroke();
    tg.lineWidth = 1;
  }
  tl.addEventListener("click", (e) => {
    const W = tl.clientWidth, t = t0 + (t1 - t0) * (e.offsetX - 8) / (W - 16);
    seek(nearest(t));
  });
  function nearest(t) {
    let lo = 0, hi = S - 1;
    while (lo < hi) { const m = (lo + hi) >> 1; if (T[m] < t) lo = m + 1; else hi = m; }
    if (lo > 0 && Math.abs(T[lo - 1] - t) <= Math.abs(T[lo] - t)) lo--;
    return lo;
  }

  // ---------------------------------------------------------------- charts
  // robust limits: the 1st..99th percentile widened by 10 %, unless everything fits in 3x that
  // span; points outside are drawn on the edge as open triangles ("clipped")
  function limits(vals, clip = true) {
    const f = Array.from(vals).filter(Number.isFinite).sort((a, b) => a - b);
    if (!f.length) return [0, 1, false];
    const q = (p) => f[Math.min(f.length - 1, Math.max(0, Math.round(p * (f.length - 1))))];
    let lo = f[0], hi = f[f.length - 1];
    const a = q(0.005), b = q(0.995), span = Math.max(b - a, 1e-12);
    let clipped = false;
    // the rule of the static τ plot (plots.robust_limits): clip when everything spans > 5x
    if (clip && hi - lo > 5 * span) { lo = Math.max(a - 0.5 * span, f[0]); hi = Math.min(b + 0.5 * span, hi); clipped = true; }
    if (hi - lo < 1e-12) { lo -= 0.5; hi += 0.5; }
    const pad = 0.04 * (hi - lo);
    return [f[0] >= 0 ? Math.max(lo - pad, 0) : lo - pad, hi + pad, clipped];
  }
  const charts = [];
  function addChart(key, title, cols, labels, extra) {
    const div = document.createElement("div");
    div.className = "chart";
    div.innerHTML = "<b></b><span class='note'></span><canvas width='600' height='150'></canvas><div class='vals'></div>";
    div.firstChild.textContent = title;
    $("charts").appendChild(div);
    const v = SER[key];
    const lim = extra === "peak" ? limits(v) : limits(v, false);
    if (lim[2]) div.children[1].textContent = "  (axis clipped to the central samples; ▲▼ mark points beyond)";
    charts.push({ key, div, cv: div.querySelector("canvas"), cols, labels, lim, extra });
  }
  addChart("beta", "β_i(t)  (> 0 safe)", N, D.agents.map((a) => a.name));
  addChart("tau", "‖τ_i(t)‖ at the samples; dashed: the round's peak over every integration step", N, D.agents.map((a) => a.name), "peak");
  addChart("ctilde", "c̃_i(t) = ĉ_i − c_i", N, D.agents.map((a) => a.name + " (c=" + a.c_true + ")"));
  addChart("V", "V(t)", 1, ["V"]);
  function drawChart(ch) {
    const cvs = ch.cv, W = (cvs.width = cvs.clientWidth || 600), H = cvs.height, q = cvs.getContext("2d");
    const v = SER[ch.key], n = ch.cols;
    let [lo, hi] = ch.lim;
    if (ch.extra === "peak") {
      D.rounds.forEach((rec) => rec.peak_tau.forEach((p) => { if (p !== null && !ch.lim[2]) hi = Math.max(hi, p * 1.04); }));
    }
    const X = (t) => 44 + (W - 52) * (t - t0) / (t1 - t0);
    const Y = (y) => 6 + (H - 22) * (1 - (y - lo) / (hi - lo));
    q.clearRect(0, 0, W, H);
    q.strokeStyle = "#ccc"; q.strokeRect(44, 6, W - 52, H - 22);
    q.fillStyle = "#555"; q.font = "10px sans-serif"; q.textAlign = "right";
    for (let i = 0; i <= 3; i++) {
      const y = lo + (hi - lo) * i / 3;
      q.fillText(Math.abs(y) >= 1e4 || (Math.abs(y) < 1e-2 && y !== 0) ? y.toExponential(1) : y.toPrecision(3), 42, Y(y) + 3);
    }
    q.textAlign = "left";
    D.rounds.forEach((rec) => {
      q.strokeStyle = "#bbb"; q.setLineDash([3, 3]);
      q.beginPath(); q.moveTo(X(rec.t0), 6); q.lineTo(X(rec.t0), H - 16); q.stroke(); q.setLineDash([]);
    });
    for (let c = 0; c < n; c++) {
      const color = n === 1 ? "#1f77b4" : D.agents[c].color;
      q.strokeStyle = color; q.lineWidth = 1.2;
      q.beginPath();
      for (let j = 0; j < S; j++) {
        const y = Math.min(hi, Math.max(lo, v[j * n + c]));
        if (j === 0 || D.round[j] !== D.round[j - 1]) q.moveTo(X(T[j]), Y(y)); else q.lineTo(X(T[j]), Y(y));
      }
      q.stroke();
      q.fillStyle = color;
      for (let j = 0; j < S; j++) {
        const y = v[j * n + c];
        if (y > hi || y < lo) {
          const yy = y > hi ? Y(hi) : Y(lo), s = y > hi ? -1 : 1, x = X(T[j]);
          q.beginPath(); q.moveTo(x, yy); q.lineTo(x - 4, yy - 6 * s); q.lineTo(x + 4, yy - 6 * s); q.closePath(); q.fill();
        }
      }
      if (ch.extra === "peak") {
        q.setLineDash([5, 3]);
        D.rounds.forEach((rec) => {
          const p = rec.peak_tau[c];
          if (p === null) return;
          q.beginPath(); q.moveTo(X(rec.t0), Y(Math.min(p, hi))); q.lineTo(X(rec.t1), Y(Math.min(p, hi))); q.stroke();
        });
        q.setLineDash([]);
      }
    }
    q.fillStyle = "#555";
    q.fillText("t [s]", W - 30, H - 3);
    const x = X(T[k]);
    q.strokeStyle = "#d00"; q.lineWidth = 1.5;
    q.beginPath(); q.moveTo(x, 4); q.lineTo(x, H - 14); q.stroke();
    q.lineWidth = 1;
    const vals = [];
    for (let c = 0; c < n; c++) {
      let s = ch.labels[c] + " " + fmt(v[k * n + c]);
      if (ch.extra === "peak") {
        const rec = D.rounds[D.round[k]];
        if (rec && rec.peak_tau[c] !== null) s += " (round peak " + fmt(rec.peak_tau[c]) + ")";
      }
      vals.push(s);
    }
    ch.div.querySelector(".vals").textContent = vals.join("   ");
  }
  function fmt(x) {
    if (!Number.isFinite(x)) return String(x);
    return Math.abs(x) >= 1e4 || (Math.abs(x) < 1e-3 && x !== 0) ? x.toExponential(3) : x.toFixed(4);
  }

  // ---------------------------------------------------------------- cursor
  const scrub = $("scrubber");
  scrub.max = String(S - 1);
  function highlight() {
    const rec = D.rounds[D.round[k]];
    const row = rec ? rec.row : -1;
    for (const tr of tbody.rows) tr.classList.toggle("current", Number(tr.dataset.row) === row);
    D.automata.forEach((au) => {
      if (!au.svg) return;
      const pos = row >= 0 ? row : 0;
      const now = new Set(au.states[Math.min(pos, au.states.length - 1)] || []);
      document.querySelectorAll('[id^="b-' + CSS.escape(au.subject) + '-q"]').forEach((el) => {
        const q = Number(el.id.slice(el.id.lastIndexOf("-q") + 2));
        el.classList.toggle("cur", now.has(q));
      });
    });
    D.automata.forEach((au) => {
      if (!au.product_svg) return;
      const pos = row >= 0 ? row : 0;
      const now = new Set(au.product_states[Math.min(pos, au.product_states.length - 1)] || []);
      au.productEl.querySelectorAll("g.st").forEach((el) => el.classList.toggle("cur", now.has(el.id)));
    });
    const evs = D.events.filter((e) => Math.abs(e.time - T[k]) < 0.02 * (t1 - t0));
    const broken = D.verification.verdicts.filter((v) => v.first_time !== null && v.first_time !== undefined && v.first_time <= T[k]);
    let text = rec ? "round " + rec.index + " (" + rec.phase + ", " + rec.status + "): " +
      Object.keys(rec.targets).map((a) => a + " " + rec.sources[a] + "→" + rec.targets[a]).join(", ") : "";
    if (evs.length) text += "   events: " + evs.map((e) => e.kind + " @" + e.time.toFixed(2) + " s").join(", ");
    if (broken.length) text += "   bad prefix completed: " + broken.map((v) => v.subject + " @" + v.first_time.toFixed(2) + " s").join(", ");
    $("now").textContent = text;
    $("now").title = evs.map((e) => e.message).join("\n");
  }
  function seek(j) {
    k = Math.max(0, Math.min(S - 1, j));
    scrub.value = String(k);
    $("clock").textContent = "t = " + T[k].toFixed(2) + " / " + T[S - 1].toFixed(2) + " s  (sample " + (k + 1) + "/" + S + ")";
    drawScene();
    drawTimeline();
    charts.forEach(drawChart);
    highlight();
  }
  scrub.addEventListener("input", () => seek(Number(scrub.value)));
  let last = null, playT = 0;
  function tick(now) {
    if (!playing) return;
    if (last !== null) {
      playT += (now - last) / 1000 * Number($("speed").value);
      if (playT >= T[S - 1]) { seek(S - 1); toggle(false); return; }
      let j = nearest(playT);
      if (T[j] > playT && j > 0) j--;
      if (j !== k) seek(j);
    }
    last = now;
    requestAnimationFrame(tick);
  }
  function toggle(on) {
    playing = on === undefined ? !playing : on;
    $("play").textContent = playing ? "❚❚" : "▶";
    last = null;
    if (playing) { if (k >= S - 1) seek(0); playT = T[k]; requestAnimationFrame(tick); }
  }
  $("play").addEventListener("click", () => toggle());
  document.addEventListener("keydown", (e) => {
    if (e.key === " " && e.target.tagName !== "SELECT") { e.preventDefault(); toggle(); }
    else if (e.key === "ArrowRight") seek(k + 1);
    else if (e.key === "ArrowLeft") seek(k - 1);
  });
  window.addEventListener("resize", () => seek(k));
  seek(0);
  // first frame drawn, ms after navigation start (the browser test reports it)
  window.ltlabsView = { seek, sample: () => k, samples: S, readyMs: performance.now(), meshes: () => showMeshes };
})();
