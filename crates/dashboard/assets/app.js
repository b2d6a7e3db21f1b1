// The live page of `tscx demo`: a bird's-eye view of the road, the explanation that
// applies now (its context and its manoeuvres, framed as in the paper), and a timeline of
// which explanation was shown when and what the car then did.
"use strict";

const COLOURS = {
  blue: "#1f6feb", red: "#d1242f", green: "#2e8b3d", yellow: "#f5c211", orange: "#e8790c",
  grey: "#8c959f", gray: "#8c959f", black: "#1d2330", white: "#ffffff", purple: "#8250df",
  brown: "#8a5a2b", cyan: "#1b9aaa", magenta: "#bf3989",
};
const BAND = ["#4c8df6", "#7a5af5", "#f08c2e", "#2aa876", "#c2417a", "#5b6b82"];

const state = {
  spec: null,
  byName: {},
  frame: null,
  active: [],          // explanations entered and not left, most recent last
  bindings: {},        // explanation -> binding
  bands: [],           // {name, t0, t1}
  uncovered: [],       // {t0, t1}
  enters: [],          // {name, t}
  outcomes: [],        // events
  duration: 30,
  now: 0,
  paused: false,      // a presenter froze the view (the drive goes on)
  lastSeq: 0,         // the last event applied
  possibleKey: "",    // the explanations possible on the last frame, joined
  predictions: {},     // explanation -> {t, at (predicted time of entry, or null), kind}
  predicted: [],       // every prediction made, for the timeline: {name, t, at}
  syncing: true,      // the history is being loaded; live events wait
  scrubbing: false,   // the scrubber is being dragged
  pending: [],
  forms: {},          // explanation -> {form, recurrence}: how an explanation history presents it
  alwaysFull: new URLSearchParams(location.search).get("full") === "1",
  view: new URLSearchParams(location.search).get("view"),  // passenger | engineer
  words: {},          // explanation -> the passenger's words under its latest binding
  lastShown: null,    // the explanation entered last
  awaiting: {},       // explanation -> its outcome is not known yet
  alert: null,        // {text, t}: an unexpectable outcome announced
  sound: false,       // the page may play sound (after a click)
};

// The passenger's view in the page's language; at sea the car is a ship.
const UI = {
  en: {
    now: "Right now", will: "What our car will do next", wont: "What it will not do", or: "or",
    waiting: "Waiting for the drive to start…",
    doing: "Our car is doing what it announced.",
    drivingOn: "Our car is driving on. Nothing needs explaining right now.",
    nothing: "Nothing to announce.",
    probably: "Probably: ",
    legend: [["green", "what our car will do"], ["blue", "one of these"], ["red", "what it will not do"]],
    engineer: "engineer view", passenger: "passenger view",
    full: "always in full", pause: "pause", resume: "resume", soundOn: "sound on", soundOff: "sound off",
  },
  de: {
    now: "Gerade", will: "Was unser Auto als Nächstes tut", wont: "Was es nicht tun wird", or: "oder",
    waiting: "Warten auf den Start der Fahrt …",
    doing: "Unser Auto tut, was es angekündigt hat.",
    drivingOn: "Unser Auto fährt weiter. Gerade gibt es nichts zu erklären.",
    nothing: "Nichts anzukündigen.",
    probably: "Wahrscheinlich: ",
    legend: [["green", "was unser Auto tun wird"], ["blue", "eines davon"], ["red", "was es nicht tun wird"]],
    engineer: "Ansicht für Fachleute", passenger: "Ansicht für Mitfahrende",
    full: "immer vollständig", pause: "Pause", resume: "weiter", soundOn: "Ton an", soundOff: "Ton aus",
  },
};

function ui() {
  const lang = (state.spec && state.spec.lang) || "en";
  const t = UI[lang] || UI.en;
  if (!(state.spec && state.spec.sea)) return t;
  const ship = (x) => (typeof x === "string"
    ? x.replace("our car", "our ship").replace("Our car", "Our ship").replace("unser Auto", "unser Schiff").replace("Unser Auto", "Unser Schiff")
    : x);
  return Object.fromEntries(Object.entries(t).map(([k, v]) => [k, Array.isArray(v) ? v.map((p) => p.map(ship)) : ship(v)]));
}

function setView(v) {
  state.view = v;
  document.body.classList.toggle("view-passenger", v === "passenger");
  document.body.classList.toggle("view-engineer", v !== "passenger");
  const b = document.getElementById("view");
  if (b) b.textContent = v === "passenger" ? ui().engineer : ui().passenger;
  const url = new URL(location.href);
  url.searchParams.set("view", v);
  history.replaceState(null, "", url);
  showPassenger();
}

// Speech: the server's recording (espeak-ng) where there is one, else the browser's
// voice; and the alarm before an unexpectable outcome is announced.
function play(url) {
  return new Promise((resolve) => {
    const a = new Audio(url);
    a.onended = resolve; a.onerror = resolve;
    a.play().catch(resolve);
  });
}

async function say(text, audio) {
  if (!state.sound || !text) return;
  if (audio && state.spec.voice === "espeak-ng") {
    // The recording is made while the page shows the words: wait for it a little.
    for (let i = 0; i < 30; i++) {
      const r = await fetch(audio, { method: "HEAD" }).catch(() => null);
      if (r && r.ok) return play(audio);
      await new Promise((ok) => setTimeout(ok, 100));
    }
  }
  if (window.speechSynthesis) {
    const u = new SpeechSynthesisUtterance(text);
    u.lang = (state.spec && state.spec.lang) || "en";
    window.speechSynthesis.speak(u);
  }
}

function passengerItem(m, caption, svg) {
  const d = el("div", { class: "p-item" });
  const pic = el("div", { class: "p-pic" });
  pic.innerHTML = svg || m.goal_svg || "";
  d.appendChild(pic);
  d.appendChild(el("div", { class: "p-caption" }, caption));
  return d;
}

// What a passenger sees: the explanation that applies; between contexts the last one
// with its manoeuvre in progress until its outcome is known; then "driving on". Never
// blank.
function showPassenger() {
  const root = document.getElementById("passenger");
  if (!root || !state.spec) return;
  const T = ui();
  document.getElementById("p-now-label").textContent = T.now;
  document.getElementById("p-will-label").textContent = T.will;
  document.getElementById("p-wont-label").textContent = T.wont;
  const legend = document.getElementById("p-legend");
  if (!legend.childElementCount) {
    for (const [c, text] of T.legend) {
      const span = el("span");
      const swatch = el("i");
      swatch.style.borderColor = `var(--${c})`;
      span.append(swatch, document.createTextNode(text));
      legend.appendChild(span);
    }
  }
  const possible = (state.frame && state.frame.possible) || [];
  const hedged = state.active.length === 0 && possible.length > 0;
  let name = hedged ? possible[0] : state.active[state.active.length - 1];
  let mode = name ? "explaining" : null;
  if (!name && state.lastShown && state.awaiting[state.lastShown]) {
    name = state.lastShown;
    mode = "in-progress";
  }
  if (!mode) mode = state.frame || state.lastSeq > 0 ? "driving-on" : "waiting";
  root.dataset.state = mode;
  root.dataset.explanation = name || "";
  const e = name && state.byName[name];
  const w = e && (state.words[name] || e.words);
  const sentence = document.getElementById("p-sentence");
  const pic = document.getElementById("p-picture");
  const willList = document.getElementById("p-will-list");
  const wontList = document.getElementById("p-wont-list");
  const willBox = document.getElementById("p-will");
  willList.replaceChildren();
  wontList.replaceChildren();
  willBox.classList.remove("green", "blue");
  if (!e || !w) {
    sentence.textContent = mode === "waiting" ? T.waiting : T.drivingOn;
    pic.replaceChildren();
    willList.appendChild(el("div", { class: "p-progress" }, T.nothing));
    wontList.appendChild(el("div", { class: "p-progress" }, T.nothing));
  } else {
    sentence.textContent = mode === "in-progress" ? T.doing : (hedged ? T.probably : "") + w.situation;
    // Pictures drawn for the binding (the objects named as the words name them) where the
    // event brought them.
    const pics = w.pictures || {};
    pic.innerHTML = pics.context || e.context.passenger_svg || "";
    willBox.classList.add(e.expectable.length > 1 ? "blue" : "green");
    e.expectable.forEach((m, i) => {
      if (i > 0) willList.appendChild(el("div", { class: "p-or" }, T.or));
      willList.appendChild(passengerItem(m, w.will[i] || m.name, (pics.will || [])[i]));
    });
    e.unexpectable.forEach((m, i) => wontList.appendChild(passengerItem(m, w.will_not[i] || m.name, (pics.will_not || [])[i])));
  }
  const alert = document.getElementById("p-alert");
  // An unexpectable outcome stays announced for 8 s of the drive.
  const on = state.alert && state.now - state.alert.t < 8;
  alert.hidden = !on;
  if (on) alert.textContent = state.alert.text;
}

// Freeze the view to talk about it; the drive and the monitor go on, and the view
// catches up when it resumes.
function setPaused(p) {
  state.paused = p;
  const b = document.getElementById("pause");
  if (b) b.textContent = p ? ui().resume : ui().pause;
  if (!p) location.reload();
}
window.tscx = { pause: () => setPaused(true), resume: () => setPaused(false), state, roadLines: (f) => roadLines(f) };

function colour(name, fallback) {
  if (!name) return fallback;
  if (name.startsWith("#")) return name;
  return COLOURS[name] || fallback;
}

function el(tag, attrs, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

// ---- the explanation that applies now ----

// The TSC drawings come from tscx itself (trusted SVG generated from the spec).
function picture(svg, cls) {
  const d = el("div", { class: "picture " + (cls || "") });
  d.innerHTML = svg || "";
  return d;
}

function manoeuvreItem(m) {
  const li = el("li");
  li.appendChild(el("b", {}, m.description || m.name));
  li.appendChild(el("span", { class: "name" }, m.name));
  if (m.svg) li.appendChild(picture(m.svg, "chart"));
  const words = el("details", { class: "text" });
  words.appendChild(el("summary", {}, "in words"));
  words.appendChild(el("div", {}, m.text));
  li.appendChild(words);
  return li;
}

function manoeuvreTitle(e, name) {
  const m = e.expectable.concat(e.unexpectable).find((m) => m.name === name);
  return m ? (m.description || m.name) : name;
}

function showExplanation() {
  const now = document.getElementById("now");
  // An entered explanation; else, under an error model, one whose context possibly
  // holds, in hedged words ("probably").
  const possible = (state.frame && state.frame.possible) || [];
  const hedged = state.active.length === 0 && possible.length > 0;
  const name = hedged ? possible[0] : state.active[state.active.length - 1];
  const e = name && state.byName[name];
  now.classList.toggle("possible", hedged);
  const exp = document.getElementById("expectable");
  const unexp = document.getElementById("unexpectable");
  const el1 = document.getElementById("expectable-list");
  const el2 = document.getElementById("unexpectable-list");
  el1.replaceChildren();
  el2.replaceChildren();
  exp.className = "frame expectable";
  unexp.className = "frame unexpectable";
  if (!e) {
    now.dataset.explanation = "";
    now.dataset.form = "";
    now.classList.remove("short", "suppressed");
    document.getElementById("recurrence").hidden = true;
    now.classList.add("uncovered");
    // Once the drive has begun (a frame, or events from the history after a resume), the
    // page never says it is waiting.
    const begun = state.frame || state.lastSeq > 0;
    document.getElementById("title").textContent = begun ? "No explanation applies (⊥)" : "Waiting for the drive to start…";
    document.getElementById("context-text").textContent = begun
      ? "This situation is not covered by the explanation model: it is logged for the designers."
      : "";
    document.getElementById("formulas").textContent = "";
    document.getElementById("context-picture").replaceChildren();
    return;
  }
  now.classList.remove("uncovered");
  now.dataset.explanation = e.name;
  // With an explanation history, a recurring explanation is shown short or not again
  // (the event says which); "always in full" overrides it.
  const f = (!hedged && state.forms[e.name]) || { form: "full", recurrence: null };
  const form = state.alwaysFull ? "full" : f.form;
  now.dataset.form = form;
  now.classList.toggle("short", form === "short");
  now.classList.toggle("suppressed", form === "suppressed");
  const rec = document.getElementById("recurrence");
  rec.hidden = !f.recurrence;
  if (f.recurrence) {
    const r = f.recurrence;
    const times = r.before === 1 ? "once" : `${r.before} times`;
    const ago = r.last.ago < 120 ? `${Math.round(r.last.ago)} s` : `${Math.round(r.last.ago / 60)} min`;
    const then = r.then_manoeuvre
      ? ` Last time the car did ${(state.byName[e.name] && manoeuvreTitle(e, r.then_manoeuvre)) || r.then_manoeuvre} (${r.then}).`
      : "";
    rec.textContent = (form === "suppressed" ? "Shown again only briefly: " : "")
      + `This situation came up ${times} before, last ${ago} ago.${then}`;
  }
  const others = hedged
    ? possible.slice(1).map((n) => (state.byName[n] && state.byName[n].title) || n)
    : [];
  document.getElementById("title").textContent = (hedged ? "Probably: " : "") + (e.title || e.name)
    + others.map((t) => ", or " + t).join("");
  document.getElementById("context-text").textContent = (e.context.description ? e.context.description + "." : e.context.text + ".")
    + (hedged ? " The measurements allow this situation but do not prove it: within the sensors' error bounds it may or may not hold." : "");
  document.getElementById("context-picture").replaceChildren(picture(e.context.svg, "context"));
  // The paper's colours: blue for several expectable manoeuvres, green for one, red for
  // the unexpectable ones.
  exp.classList.add(e.expectable.length > 1 ? "frame-blue" : "frame-green");
  unexp.classList.add("frame-red");
  e.expectable.forEach((m) => el1.appendChild(manoeuvreItem(m)));
  e.unexpectable.forEach((m) => el2.appendChild(manoeuvreItem(m)));
  // One blank line between the parts: they are joined with it.
  const lines = ["In words: " + e.context.text + ".", e.context.name + " = " + e.context.formula.join("\n     ")];
  for (const [kind, list] of [["F_E", e.expectable], ["F_V", e.unexpectable]]) {
    for (const m of list) lines.push(kind + " " + m.name + " = " + m.formula.join("\n     "));
  }
  document.getElementById("formulas").textContent = lines.join("\n\n");
}

// ---- events ----

function onEvent(ev, live) {
  if (ev.seq !== undefined) {
    if (ev.seq <= state.lastSeq) return;
    state.lastSeq = ev.seq;
  }
  const t = ev.t === null || ev.t === undefined ? state.now : ev.t;
  switch (ev.event) {
    case "predict":
      state.predictions[ev.explanation] = { t, at: ev.in === null || ev.in === undefined ? null : t + ev.in, kind: ev.kind };
      state.predicted.push({ name: ev.explanation, t, at: state.predictions[ev.explanation].at });
      break;
    case "withdraw":
      delete state.predictions[ev.explanation];
      break;
    case "enter":
      if (ev.words) state.words[ev.explanation] = ev.words;
      state.lastShown = ev.explanation;
      state.awaiting[ev.explanation] = true;
      if (live && ev.words) say(ev.words.spoken, ev.words.audio);
      delete state.predictions[ev.explanation];
      state.active = state.active.filter((n) => n !== ev.explanation).concat([ev.explanation]);
      state.bindings[ev.explanation] = ev.binding || {};
      state.forms[ev.explanation] = { form: ev.presentation || "full", recurrence: ev.recurrence || null };
      state.bands.push({ name: ev.explanation, t0: t, t1: null });
      state.enters.push({ name: ev.explanation, t });
      break;
    case "leave":
      state.active = state.active.filter((n) => n !== ev.explanation);
      for (const b of state.bands) if (b.name === ev.explanation && b.t1 === null) b.t1 = t;
      break;
    case "uncovered":
      state.uncovered.push({ t0: t, t1: null });
      break;
    case "covered":
    case "uncovered_unknown":
      for (const u of state.uncovered) if (u.t1 === null) u.t1 = t;
      break;
    case "rebind":
      state.bindings[ev.explanation] = ev.binding || {};
      if (ev.words) state.words[ev.explanation] = ev.words;
      break;
    case "outcome":
      state.outcomes.push(ev);
      state.awaiting[ev.explanation] = false;
      if (ev.kind === "unexpectable" && ev.announcement) {
        state.alert = { text: ev.announcement, t };
        if (live) play("/alarm.wav").then(() => say(ev.announcement, ev.audio));
      }
      addOutcome(ev);
      break;
    default:
      break;
  }
  if (live || ev.event === "enter" || ev.event === "leave") showExplanation();
  if (live || ev.event === "outcome") showPassenger();
}

function addOutcome(ev) {
  const ul = document.getElementById("outcomes");
  const kind = ev.kind || "none";
  const mark = kind === "expectable" ? "✓" : kind === "unexpectable" ? "✗" : "–";
  const what = !ev.manoeuvre
    ? "no manoeuvre"
    : ev.lead_time === null || ev.lead_time === undefined
      ? `${ev.manoeuvre}, which the situation already implied (no onset)`
      : `${ev.manoeuvre}, begun ${ev.lead_time.toFixed(1)} s after the explanation appeared`;
  ul.appendChild(el("li", { class: kind }, `${mark} ${ev.explanation}: ${kind} — ${what}`));
}

function reset() {
  state.forms = {};
  state.words = {};
  state.lastShown = null;
  state.awaiting = {};
  state.alert = null;
  state.lastSeq = 0;
  state.active = [];
  state.bands = [];
  state.uncovered = [];
  state.enters = [];
  state.outcomes = [];
  state.predictions = {};
  state.predicted = [];
  document.getElementById("outcomes").replaceChildren();
  showExplanation();
  showPassenger();
}

// What is coming up: the contexts predicted to hold soon, with a countdown where
// kinematics gives one, and the ones the explanation model expects next.
function showComing() {
  const box = document.getElementById("coming");
  const items = Object.entries(state.predictions).map(([name, p]) => {
    const title = (state.byName[name] && state.byName[name].title) || name;
    if (p.at === null) return { order: Infinity, text: `Expected next: ${title}` };
    const left = Math.max(0, p.at - state.now);
    return { order: left, text: `Coming up in ${left.toFixed(1)} s: ${title}` };
  });
  items.sort((a, b) => a.order - b.order);
  box.hidden = items.length === 0;
  box.replaceChildren(...items.map((i) => el("div", { class: "coming-item" }, i.text)));
}

// ---- the bird's-eye view ----

// A recording on a map: the map's lanes around ego, turned so that the road at ego points
// right, at one scale in both directions (a curve looks like a curve).
function drawMap(ctx, W, H, f, ego) {
  const m = f.map;
  const x0 = -25, x1 = 55;
  const k = W / (x1 - x0);
  const c = Math.cos(m.hdg), s = Math.sin(m.hdg);
  // Map point -> canvas: about ego, turned by the road's heading; y up is left.
  const P = (x, y) => {
    const dx = x - m.ego[0], dy = y - m.ego[1];
    const u = dx * c + dy * s, w = -dx * s + dy * c;
    return [(u - x0) * k, H / 2 - w * k];
  };
  const lines = m.lines || [];
  if (lines.length >= 2) {
    const a = lines[0].pts, b = lines[lines.length - 1].pts;
    ctx.fillStyle = "#4a4f57";
    ctx.beginPath();
    a.forEach((p, i) => { const q = P(p[0], p[1]); if (i === 0) ctx.moveTo(q[0], q[1]); else ctx.lineTo(q[0], q[1]); });
    for (let i = b.length - 1; i >= 0; i--) { const q = P(b[i][0], b[i][1]); ctx.lineTo(q[0], q[1]); }
    ctx.closePath(); ctx.fill();
  }
  ctx.strokeStyle = "#ffffff";
  for (const l of lines) {
    ctx.lineWidth = l.dashed ? 2.5 : 3;
    ctx.setLineDash(l.dashed ? [6 * k, 6 * k] : []);
    ctx.beginPath();
    l.pts.forEach((p, i) => { const q = P(p[0], p[1]); if (i === 0) ctx.moveTo(q[0], q[1]); else ctx.lineTo(q[0], q[1]); });
    ctx.stroke();
  }
  ctx.setLineDash([]);
  return (o) => (o.mx === undefined ? null : P(o.mx, o.my));
}

// The lane lines of the frame's road, from right to left: the spec names each road
// class's lines; without a road, the simulator's two lanes.
function roadLines(f) {
  const roads = (state.spec && state.spec.roads) || {};
  for (const o of f.fixed || []) {
    const names = roads[o.class];
    if (!names) continue;
    const ys = names.map((n) => o.values[n]).filter((y) => typeof y === "number");
    if (ys.length >= 2) return ys.sort((a, b) => a - b);
  }
  return [-3.5, 0, 3.5];
}

function drawRoad() {
  const canvas = document.getElementById("road");
  const ctx = canvas.getContext("2d");
  const W = canvas.width, H = canvas.height;
  ctx.fillStyle = "#cfe3c4";
  ctx.fillRect(0, 0, W, H);
  const f = state.frame;
  if (!f) return;
  if (f.map) {
    const egoMap = f.objects.find((o) => o.id === "ego") || f.objects[0];
    if (!egoMap) return;
    const at = drawMap(ctx, W, H, f, egoMap);
    drawCars(ctx, f, W / 80, W / 80, at);
    return;
  }
  const ego = f.objects.find((o) => o.id === "ego") || f.objects[0];
  if (!ego) return;
  if (state.spec && state.spec.sea) {
    drawSea(ctx, W, H, f, ego);
    return;
  }
  const x0 = ego.x - 25, x1 = ego.x + 55;
  const sx = W / (x1 - x0);
  const lines = roadLines(f);
  const right = lines[0], left = lines[lines.length - 1];
  // The road and its hard shoulder fill the height, with a margin for the verges.
  const sy = H / Math.max(12, left - right + 5.5);
  const X = (x) => (x - x0) * sx;
  const Y = (y) => H / 2 - (y - (left + right - 1.4) / 2) * sy;
  // Hard shoulder and carriageway.
  ctx.fillStyle = "#b9bcc1";
  ctx.fillRect(0, Y(right), W, 1.4 * sy);
  ctx.fillStyle = "#4a4f57";
  ctx.fillRect(0, Y(left), W, (left - right) * sy);
  ctx.strokeStyle = "#ffffff";
  ctx.lineWidth = 3;
  for (const y of [right, left]) {
    ctx.beginPath(); ctx.moveTo(0, Y(y)); ctx.lineTo(W, Y(y)); ctx.stroke();
  }
  // The dashed lines between lanes move with the road.
  ctx.lineWidth = 2.5;
  const dash = 6, gap = 6;
  const start = Math.floor(x0 / (dash + gap)) * (dash + gap);
  for (const y of lines.slice(1, -1)) {
    for (let x = start; x < x1; x += dash + gap) {
      ctx.beginPath(); ctx.moveTo(X(x), Y(y)); ctx.lineTo(X(x + dash), Y(y)); ctx.stroke();
    }
  }
  drawCars(ctx, f, sx, sy, (c) => [X(c.x), Y(c.y)]);
}

// At sea: a plot round the own ship, its heading to the right and port up, with range
// rings every kilometre; each vessel as a hull on its course (relative to ours) with a
// course vector, its name and speed in knots.
function drawSea(ctx, W, H, f, ego) {
  ctx.fillStyle = "#dbeaf6";
  ctx.fillRect(0, 0, W, H);
  const cx = W * 0.35, cy = H / 2;
  const s = (H / 2 - 12) / 2000;  // 2 km to the top and bottom edges
  const name = state.active[state.active.length - 1];
  const other = name && state.bindings[name] && state.bindings[name].other;
  ctx.strokeStyle = "#a9c6e2"; ctx.lineWidth = 1; ctx.fillStyle = "#5b7a99";
  ctx.font = "12px system-ui, sans-serif";
  for (let km = 1; km <= 5; km++) {
    ctx.beginPath(); ctx.arc(cx, cy, km * 1000 * s, 0, 2 * Math.PI); ctx.stroke();
    ctx.fillText(`${km} km`, cx + km * 1000 * s + 3, cy - 4);
  }
  ctx.setLineDash([6, 5]);
  ctx.beginPath(); ctx.moveTo(0, cy); ctx.lineTo(W, cy); ctx.stroke();
  ctx.setLineDash([]);
  const roles = state.spec ? state.spec.colours : {};
  for (const c of f.objects) {
    const isEgo = c.id === ego.id;
    const x = cx + (c.x - ego.x) * s, y = cy - (c.y - ego.y) * s;
    const heading = isEgo ? 0 : (typeof c.course === "number" ? c.course : 0);
    const fill = isEgo ? colour(roles.ego, COLOURS.blue) : c.id === other ? colour(roles.other, COLOURS.red) : COLOURS.grey;
    ctx.save();
    ctx.translate(x, y); ctx.rotate(heading);
    ctx.strokeStyle = "#1d2330"; ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.moveTo(14, 0); ctx.lineTo(14 + 4 * c.v, 0); ctx.stroke();
    ctx.fillStyle = fill;
    ctx.beginPath();
    ctx.moveTo(-14, -6); ctx.lineTo(4, -6); ctx.quadraticCurveTo(12, -6, 14, 0);
    ctx.quadraticCurveTo(12, 6, 4, 6); ctx.lineTo(-14, 6); ctx.closePath();
    ctx.fill(); ctx.stroke();
    ctx.restore();
    ctx.fillStyle = "#1d2330"; ctx.font = "bold 13px system-ui, sans-serif";
    ctx.fillText(`${c.id}  ${(c.v / 0.514444).toFixed(1)} kn`, x - 14, y + 22);
  }
}

// The cars, the distance to the car the explanation is about, and the indicators; `at`
// gives a car's place on the canvas.
function drawCars(ctx, f, sx, sy, at) {
  const ego = f.objects.find((o) => o.id === "ego") || f.objects[0];
  const name = state.active[state.active.length - 1];
  const binding = (name && state.bindings[name]) || {};
  // The object the explanation is about: its `other`, else the first role bound to a
  // vehicle of the frame.
  const role = "other" in binding ? "other"
    : Object.keys(binding).find((r) => f.objects.some((c) => c.id === binding[r] && c.id !== ego.id));
  const other = role && binding[role];
  const o = other && f.objects.find((c) => c.id === other);
  const pe = at(ego), po = o && at(o);
  if (o && pe && po) {
    ctx.strokeStyle = "#ffffff"; ctx.setLineDash([4, 4]); ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.moveTo(pe[0], pe[1]); ctx.lineTo(po[0], po[1]); ctx.stroke();
    ctx.setLineDash([]);
  }
  // Labels go where no other label is, inside the canvas, on a dark pill so that lane
  // lines do not strike through them; the page keeps their boxes (window.tscx.labels).
  const W = ctx.canvas.width, H = ctx.canvas.height;
  const placed = [];
  const label = (text, x, y, font, alternatives) => {
    ctx.font = font;
    const w = ctx.measureText(text).width + 10, h = 20;
    for (const [dx, dy] of [[0, 0]].concat(alternatives || [])) {
      const bx = Math.min(Math.max(2, x + dx - 5), W - w - 2), by = Math.min(Math.max(2, y + dy - 15), H - h - 2);
      const free = placed.every((p) => bx + w <= p.x || p.x + p.w <= bx || by + h <= p.y || p.y + p.h <= by);
      if (free) {
        ctx.fillStyle = "rgba(24, 32, 46, .72)";
        roundRect(ctx, bx, by, w, h, 6); ctx.fill();
        ctx.fillStyle = "#ffffff";
        ctx.fillText(text, bx + 5, by + 15);
        placed.push({ x: bx, y: by, w, h, text });
        return;
      }
    }
    // No free place: the last alternative, still inside the canvas.
    const [dx, dy] = (alternatives || [[0, 0]]).slice(-1)[0];
    const bx = Math.min(Math.max(2, x + dx - 5), W - w - 2), by = Math.min(Math.max(2, y + dy - 15), H - h - 2);
    ctx.fillStyle = "rgba(24, 32, 46, .72)";
    roundRect(ctx, bx, by, w, h, 6); ctx.fill();
    ctx.fillStyle = "#ffffff";
    ctx.fillText(text, bx + 5, by + 15);
    placed.push({ x: bx, y: by, w, h, text });
  };
  const blink = Math.floor(f.t * 3) % 2 === 0;
  const roles = state.spec ? state.spec.colours : {};
  const speedLabels = [];
  for (const c of f.objects) {
    const p = at(c);
    if (!p) continue;
    const isEgo = c.id === "ego";
    const fill = isEgo ? colour(roles.ego, COLOURS.blue) : c.id === other ? colour(roles[role], COLOURS.red) : COLOURS.grey;
    const L = 4.5 * sx, Wd = 1.9 * sy;
    const [cx, cy] = p;
    ctx.fillStyle = "rgba(0,0,0,.25)";
    roundRect(ctx, cx - L / 2 + 3, cy - Wd / 2 + 3, L, Wd, 6); ctx.fill();
    ctx.fillStyle = fill;
    roundRect(ctx, cx - L / 2, cy - Wd / 2, L, Wd, 6); ctx.fill();
    ctx.fillStyle = "rgba(255,255,255,.55)";
    roundRect(ctx, cx + L * 0.12, cy - Wd * 0.38, L * 0.2, Wd * 0.76, 3); ctx.fill();
    // Indicator blobs at the front corners.
    for (const [on, side] of [[c.l, -1], [c.r, 1]]) {
      if (on && blink) {
        ctx.fillStyle = COLOURS.yellow;
        ctx.beginPath(); ctx.arc(cx + L / 2 - 4, cy + side * (Wd / 2 - 2), 6, 0, 2 * Math.PI); ctx.fill();
      }
    }
    // A siren: a blue light on the roof, flashing.
    if (c.siren && blink) {
      ctx.fillStyle = "#2f6fdf";
      ctx.beginPath(); ctx.arc(cx - L * 0.1, cy, Math.min(8, Wd / 3), 0, 2 * Math.PI); ctx.fill();
    }
    speedLabels.push([`${c.id}  ${(c.v * 3.6).toFixed(0)} km/h`, cx - L / 2, cy + Wd / 2 + 18, Wd]);
  }
  // Speeds below each car (or above it, where that is taken), then the distance.
  for (const [text, x, y, wd] of speedLabels) {
    label(text, x, y, "bold 15px system-ui, sans-serif", [[0, -(wd + 40)], [60, 0], [-60, 0], [0, 24]]);
  }
  if (o && pe && po) {
    // Along the road: the road frame's x, whatever the curve.
    label(`${Math.abs(o.x - ego.x).toFixed(1)} m`, (pe[0] + po[0]) / 2 - 20, (pe[1] + po[1]) / 2 - 8,
      "bold 16px system-ui, sans-serif", [[0, -24], [0, 26], [0, -48], [0, 50]]);
  }
  window.tscx.labels = placed;
}

function roundRect(ctx, x, y, w, h, r) {
  ctx.beginPath();
  ctx.moveTo(x + r, y);
  ctx.arcTo(x + w, y, x + w, y + h, r);
  ctx.arcTo(x + w, y + h, x, y + h, r);
  ctx.arcTo(x, y + h, x, y, r);
  ctx.arcTo(x, y, x + w, y, r);
  ctx.closePath();
}

// ---- the timeline, after the paper's evaluation figure ----

function drawTimeline() {
  const svg = document.getElementById("timeline");
  const names = state.spec ? state.spec.explanations.map((e) => e.name) : [];
  const rows = names.concat(["⊥"]);
  // Draw in the element's own pixels, so that text keeps its proportions.
  const W = Math.max(400, Math.round(svg.getBoundingClientRect().width)), left = 110, top = 8, rowH = 28;
  const T = Math.max(state.duration, state.now);
  const X = (t) => left + (t / T) * (W - left - 10);
  const parts = [];
  rows.forEach((n, i) => {
    const y = top + i * rowH;
    parts.push(`<text x="4" y="${y + 18}" font-size="14" fill="#5d6778">${n}</text>`);
    parts.push(`<rect x="${left}" y="${y + 4}" width="${W - left - 10}" height="${rowH - 8}" fill="#f3f5f8" rx="4"/>`);
  });
  for (const b of state.bands) {
    const i = names.indexOf(b.name);
    if (i < 0) continue;
    const t1 = b.t1 === null ? state.now : b.t1;
    parts.push(`<rect x="${X(b.t0)}" y="${top + i * rowH + 4}" width="${Math.max(2, X(t1) - X(b.t0))}" height="${rowH - 8}" fill="${BAND[i % BAND.length]}" rx="4"/>`);
  }
  const ui = rows.length - 1;
  for (const u of state.uncovered) {
    const t1 = u.t1 === null ? state.now : u.t1;
    parts.push(`<rect x="${X(u.t0)}" y="${top + ui * rowH + 4}" width="${Math.max(2, X(t1) - X(u.t0))}" height="${rowH - 8}" fill="#8c959f" opacity=".6" rx="4"/>`);
  }
  // Predictions: a hollow triangle where one was made, a thin line to the time it
  // predicted (kinematic ones), on the predicted explanation's row.
  for (const p of state.predicted) {
    const i = names.indexOf(p.name);
    if (i < 0) continue;
    const y = top + i * rowH + rowH / 2;
    if (p.at !== null) {
      parts.push(`<line x1="${X(p.t)}" x2="${X(p.at)}" y1="${y}" y2="${y}" stroke="#c98a00" stroke-width="1.5" opacity=".7" class="prediction"/>`);
    }
    parts.push(`<path d="M${X(p.t)},${y - 6} L${X(p.t) + 6},${y + 5} L${X(p.t) - 6},${y + 5} Z" fill="#fff" stroke="#c98a00" stroke-width="1.5" class="prediction"/>`);
  }
  // Dashed lines where a monitor first recognises its context.
  for (const e of state.enters) {
    parts.push(`<line x1="${X(e.t)}" x2="${X(e.t)}" y1="${top}" y2="${top + rows.length * rowH}" stroke="#1d2330" stroke-dasharray="3,3" opacity=".45"/>`);
  }
  for (const o of state.outcomes) {
    const i = names.indexOf(o.explanation);
    if (i < 0 || o.t === null) continue;
    const fill = o.kind === "expectable" ? "#2e8b3d" : o.kind === "unexpectable" ? "#d1242f" : "#8c959f";
    const cy = top + i * rowH + rowH / 2;
    parts.push(`<circle cx="${X(o.t)}" cy="${cy}" r="7" fill="${fill}" stroke="#fff" stroke-width="2"/>`);
    if (o.lead_time !== null && o.lead_time !== undefined) {
      parts.push(`<text x="${X(o.t) + 10}" y="${cy + 5}" font-size="12" fill="#1d2330">${o.lead_time.toFixed(1)} s</text>`);
    }
  }
  const axisY = top + rows.length * rowH + 14;
  // About a dozen ticks, on round numbers of seconds.
  const tick = [5, 10, 20, 30, 60, 120, 300, 600].find((d) => T / d <= 14) || 1200;
  for (let s = 0; s <= T; s += tick) {
    parts.push(`<text x="${X(s) - 6}" y="${axisY}" font-size="12" fill="#5d6778">${s}</text>`);
  }
  parts.push(`<line x1="${X(state.now)}" x2="${X(state.now)}" y1="${top}" y2="${top + rows.length * rowH}" stroke="#d1242f" stroke-width="2"/>`);
  svg.setAttribute("viewBox", `0 0 ${W} ${axisY + 6}`);
  svg.style.height = `${axisY + 6}px`;
  svg.innerHTML = parts.join("");
}

// ---- wiring ----

function render() {
  drawRoad();
  drawTimeline();
  showComing();
  requestAnimationFrame(render);
}

async function start() {
  const spec = await (await fetch("/api/spec")).json();
  state.spec = spec;
  state.duration = spec.scenario ? spec.scenario.duration : 30;
  // At sea the automated vehicle is a ship.
  if (spec.sea) {
    for (const el of document.querySelectorAll(".label, h2")) el.textContent = el.textContent.replace("the car", "our ship").replace("The car", "Our ship");
  }
  for (const e of spec.explanations) state.byName[e.name] = e;
  document.documentElement.lang = spec.lang || "en";
  // The header's controls in the page's language.
  document.getElementById("pause").textContent = ui().pause;
  const fullLabel = document.querySelector("label.full");
  if (fullLabel) fullLabel.lastChild.textContent = " " + ui().full;
  setView(state.view || spec.view || "passenger");
  document.getElementById("view").addEventListener("click", () => setView(state.view === "passenger" ? "engineer" : "passenger"));
  const sound = document.getElementById("sound");
  if (spec.speak || spec.voice) {
    sound.hidden = false;
    sound.textContent = ui().soundOn;
    sound.addEventListener("click", () => { state.sound = !state.sound; sound.textContent = state.sound ? ui().soundOff : ui().soundOn; });
  }
  document.getElementById("scenario").textContent = spec.scenario ? `${spec.replay ? "replay" : "scenario"}: ${spec.scenario.name}` : "";
  // A recording can be scrubbed: the replay starts over at the time chosen.
  const scrub = document.getElementById("scrub");
  if (spec.replay) {
    scrub.hidden = false;
    scrub.max = String(spec.replay.t1 - spec.replay.t0);
    scrub.addEventListener("input", () => { state.scrubbing = true; });
    scrub.addEventListener("change", () => {
      state.scrubbing = false;
      fetch(`/api/seek?t=${scrub.value}`);
    });
  }
  const source = new EventSource("/events");
  const link = document.getElementById("link");
  // On every (re)connection: rebuild from the history, then apply what arrived meanwhile.
  source.onopen = async () => {
    link.textContent = "live"; link.classList.remove("off");
    state.syncing = true;
    try {
      const history = await (await fetch("/api/history")).json();
      reset();
      for (const ev of history) onEvent(ev, false);
    } finally {
      state.syncing = false;
      for (const ev of state.pending.splice(0)) onEvent(ev, true);
      showExplanation();
      showPassenger();
    }
  };
  source.onerror = () => { link.textContent = "reconnecting…"; link.classList.add("off"); };
  source.addEventListener("frame", (m) => {
    if (state.paused) return;
    state.frame = JSON.parse(m.data);
    state.now = state.frame.t;
    const key = (state.frame.possible || []).join(",");
    if (key !== state.possibleKey) {
      state.possibleKey = key;
      showExplanation();
    }
    if (state.spec && state.spec.replay && !state.scrubbing) {
      document.getElementById("scrub").value = String(state.now - state.spec.replay.t0);
    }
    document.getElementById("clock").textContent = `t = ${state.now.toFixed(1)} s`;
    if (state.alert || document.getElementById("passenger").dataset.state === "waiting") showPassenger();
  });
  source.addEventListener("tscx", (m) => {
    if (state.paused) return;
    const ev = JSON.parse(m.data);
    if (state.syncing) state.pending.push(ev); else onEvent(ev, true);
  });
  source.addEventListener("reset", () => { if (!state.paused) reset(); });
  document.getElementById("pause").addEventListener("click", () => setPaused(!state.paused));
  const full = document.getElementById("full");
  full.checked = state.alwaysFull;
  full.addEventListener("change", () => { state.alwaysFull = full.checked; showExplanation(); });
  document.addEventListener("keydown", (e) => { if (e.key === " ") { e.preventDefault(); setPaused(!state.paused); } });
  requestAnimationFrame(render);
}

start().catch((e) => {
  document.getElementById("title").textContent = "Cannot reach the demo: " + e.message;
});
