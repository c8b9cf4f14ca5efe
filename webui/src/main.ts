/** The Taskstack playground: every control writes through the REST API; state follows the
 *  WebSocket telemetry stream (version counter) and GET /api/stack. */
import "./style.css";
import { api, ApiError, type PresetList, type SolverSettings, type TelemetryMessage } from "./api";
import { Plots } from "./plots";
import {
  dropIndex,
  gammaToSlider,
  levelViolation,
  moveLevel,
  moveTask,
  setGamma,
  sliderToGamma,
  stepMove,
  violationClass,
  type StackDocument,
  type StackView,
} from "./stack";
import { TelemetryBuffer } from "./telemetry";
import { draggable, dropTarget as registerDrop, type Payload } from "./drag";

const $ = <T extends HTMLElement = HTMLElement>(id: string) => document.getElementById(id) as T;

const state = {
  view: null as StackView | null,
  preview: null as StackDocument | null, // an edit in flight, shown until the reply
  solver: null as SolverSettings | null,
  presets: null as PresetList | null,
  last: null as TelemetryMessage | null,
  generation: -1,
  pending: 0,
  serverUp: true,
  wsOpen: false,
  viserUrl: undefined as string | null | undefined,
};

const buf = new TelemetryBuffer(10);
const plots = new Plots(buf, [
  { kind: "violations", title: "Violation per level (ℓ1, log)", el: $("plot-violations") },
  { kind: "sparsity", title: "Joints actuated", el: $("plot-sparsity") },
  { kind: "solve-time", title: "Solve time [µs]", el: $("plot-solve-time") },
  { kind: "joint-velocities", title: "Joint velocities q̇ [rad/s]", el: $("plot-joint-velocities") },
]);

// ------------------------------------------------------------------ messages
let errorTimer: number | undefined;
function showError(err: unknown): void {
  const msg = err instanceof ApiError || err instanceof Error ? err.message : String(err);
  $("error-text").textContent = msg;
  $("error").hidden = false;
  window.clearTimeout(errorTimer);
  errorTimer = window.setTimeout(() => ($("error").hidden = true), 12000);
  if (err instanceof ApiError && err.status === 0) setServerUp(false);
}
$("error-close").addEventListener("click", () => ($("error").hidden = true));

function setServerUp(up: boolean): void {
  if (state.serverUp === up && (up || !$("server-down").hidden)) return;
  state.serverUp = up;
  const el = $("server-down");
  el.hidden = up;
  el.textContent = up
    ? ""
    : `The Taskstack server at ${location.host} does not answer. The page retries every 2 s; ` +
      "edits are disabled until it is back (start it with `taskstack serve`).";
  document.body.classList.toggle("offline", !up);
  updateConnection();
}

function updateConnection(): void {
  const el = $("connection");
  if (!state.serverUp) {
    el.textContent = "server down";
    el.className = "conn bad";
  } else if (!state.wsOpen) {
    el.textContent = "telemetry: reconnecting…";
    el.className = "conn warn";
  } else {
    el.textContent = "live";
    el.className = "conn ok";
  }
}

/** Run an edit: preview it, send it, take the server's reply (or show why it was refused). */
async function edit(request: () => Promise<unknown>, preview?: () => StackDocument): Promise<void> {
  if (!state.serverUp) {
    showError(new ApiError(0, "the server does not answer: the edit was not sent"));
    return;
  }
  state.pending++;
  let failed = false;
  try {
    if (preview && state.view) {
      try {
        state.preview = preview();
        renderStack();
      } catch (err) {
        state.preview = null;
        throw err;
      }
    }
    const reply = await request();
    if (reply && typeof reply === "object" && "document" in reply) takeStack(reply as StackView);
    $("error").hidden = true;
  } catch (err) {
    showError(err);
    await refresh().catch(() => undefined);
    failed = true;
  } finally {
    state.pending--;
    state.preview = null;
    renderStack(failed); // a refused edit: every input back to what is in force
  }
}

// ------------------------------------------------------------------ server state
function takeStack(v: StackView): void {
  if (state.view && v.version < state.view.version) return; // an older reply
  state.view = v;
  renderStack();
}

let refreshing: Promise<void> | null = null;
/** Re-read the stack and the solver settings (one request pair at a time). */
function refresh(): Promise<void> {
  refreshing ??= (async () => {
    try {
      const [v, s] = await Promise.all([api.stack(), api.solver()]);
      state.view = null;
      takeStack(v);
      state.solver = s;
      renderSolver();
    } finally {
      refreshing = null;
    }
  })();
  return refreshing;
}

async function refreshPresets(): Promise<void> {
  state.presets = await api.presets();
  const sel = $<HTMLSelectElement>("preset");
  sel.replaceChildren(
    ...state.presets.presets.map((p) => {
      const o = document.createElement("option");
      o.value = p.name;
      o.textContent = p.name;
      o.title = p.description;
      return o;
    }),
  );
  sel.value = state.presets.current;
}

// ------------------------------------------------------------------ stack panel
function doc(): StackDocument | null {
  return state.preview ?? state.view?.document ?? null;
}

let rendered = "";
/** Re-render the stack panel when what it shows changed (not on every reply or poll). */
function renderStack(force = false): void {
  const d = doc();
  const root = $("stack");
  if (!d || !state.view) {
    root.textContent = "loading the stack…";
    rendered = "";
    return;
  }
  const key = JSON.stringify([d, state.view.disabled, state.solver?.gamma ?? null]);
  if (key === rendered && !force) {
    root.dataset.version = String(state.view.version);
    updateViolations();
    return;
  }
  rendered = key;
  // keep a γ field the user is typing into
  const focused = document.activeElement as HTMLElement | null;
  const keep = focused && root.contains(focused) && focused.tagName === "INPUT" && (focused as HTMLInputElement).type === "number"
    ? focused.dataset.testid : undefined;
  const disabled = new Set(state.view.disabled);
  const cards = d.levels.map((lv, k) => levelCard(d, k, disabled));
  const zone = document.createElement("div");
  zone.className = "new-level";
  zone.dataset.testid = "new-level";
  zone.textContent = "+ drop a task here: new lowest level";
  dropTarget(zone, d.levels.length, null);
  root.replaceChildren(...cards, zone);
  root.dataset.version = String(state.view.version);
  root.classList.toggle("busy", state.preview !== null);
  if (keep) (root.querySelector(`[data-testid="${keep}"]`) as HTMLInputElement | null)?.focus();
  updateViolations();
}

function button(label: string, title: string, testid: string, onClick: () => void, enabled = true): HTMLButtonElement {
  const b = document.createElement("button");
  b.type = "button";
  b.textContent = label;
  b.title = title;
  b.setAttribute("aria-label", title);
  b.dataset.testid = testid;
  b.disabled = !enabled;
  b.addEventListener("click", (e) => {
    e.stopPropagation();
    onClick();
  });
  return b;
}

function levelCard(d: StackDocument, k: number, disabled: Set<string>): HTMLElement {
  const lv = d.levels[k];
  const hard = k === 0;
  const card = document.createElement("div");
  card.className = `level${hard ? " hard" : ""}`;
  card.dataset.testid = `level-${k}`;
  card.dataset.level = String(k);
  card.dataset.name = lv.name;

  const head = document.createElement("div");
  head.className = "level-head";
  const title = document.createElement("span");
  title.className = "level-title";
  title.textContent = hard ? `0 · hard · ${lv.name}` : `≡ ${k} · ${lv.name}`;
  title.title = hard ? "level 0: hard constraints, always first" : `level ${k}: ${lv.name} (drag to reorder)`;
  head.append(title);
  if (!hard) {
    head.title = "drag to reorder levels";
    draggable(head, card, { kind: "level", id: String(k) });
    const n = d.levels.length;
    head.append(
      button("▲", `move level ${k} up`, `level-up-${k}`, () => levelMove(k, k - 1), k > 1),
      button("▼", `move level ${k} down`, `level-down-${k}`, () => levelMove(k, k + 1), k < n - 1),
    );
    head.insertBefore(gammaRow(d, k), head.children[1]);
    const badge = document.createElement("span");
    badge.className = "viol unknown";
    badge.dataset.testid = `violation-${k}`;
    badge.textContent = "–";
    head.append(badge);
  } else {
    const lock = document.createElement("span");
    lock.className = "locked";
    lock.textContent = "locked";
    head.append(lock);
  }
  card.append(head);

  const chips = document.createElement("div");
  chips.className = "chips";
  lv.tasks.forEach((t) => chips.append(chip(d, k, t.name, t.type, disabled.has(t.name))));
  card.append(chips);
  if (!hard) dropTarget(card, k, chips);
  return card;
}

function gammaRow(d: StackDocument, k: number): HTMLElement {
  const lv = d.levels[k];
  const row = document.createElement("div");
  row.className = "gamma";
  const def = state.solver?.gamma ?? null;
  const label = document.createElement("span");
  label.textContent = "γ";

  const num = document.createElement("input");
  num.type = "number";
  num.min = "0";
  num.step = "any";
  num.dataset.testid = `gamma-${k}`;
  num.placeholder = def === null ? "default" : `default ${def}`;
  num.value = lv.gamma == null ? "" : String(lv.gamma);
  num.title = "γ of this level (empty = the solver's default)";
  const slider = document.createElement("input");
  slider.type = "range";
  slider.min = "-2";
  slider.max = "6";
  slider.step = "0.05";
  slider.dataset.testid = `gamma-slider-${k}`;
  slider.value = String(gammaToSlider(lv.gamma ?? def ?? 100));
  slider.title = "γ, log scale 0.01 … 10⁶";
  const send = (g: number | null) => {
    const name = lv.name;
    const cur = state.view?.document.levels.findIndex((l) => l.name === name) ?? k;
    edit(() => api.patchLevel(cur, g), () => setGamma(state.view!.document, cur, g));
  };
  num.addEventListener("change", () => {
    const text = num.value.trim();
    if (text === "") return send(null);
    const g = Number(text);
    if (!(Number.isFinite(g) && g > 0)) {
      showError(new Error(`γ of level ${k} must be a number > 0, got '${text}'`));
      renderStack(true);
      return;
    }
    send(g);
  });
  num.addEventListener("keydown", (e) => {
    if (e.key === "Enter") num.blur();
  });
  slider.addEventListener("input", () => (num.value = String(sliderToGamma(Number(slider.value)))));
  slider.addEventListener("change", () => send(sliderToGamma(Number(slider.value))));
  row.append(label, num, slider);
  return row;
}

function chip(d: StackDocument, k: number, name: string, type: string, off: boolean): HTMLElement {
  const c = document.createElement("div");
  c.className = `chip${off ? " off" : ""}`;
  c.dataset.testid = `task-${name}`;
  c.dataset.task = name;
  c.title = `${name} (${type})${off ? " — switched off" : ""}`;
  const text = document.createElement("span");
  text.className = "chip-name";
  text.textContent = name;
  const toggle = document.createElement("input");
  toggle.type = "checkbox";
  toggle.checked = !off;
  toggle.dataset.testid = `enable-${name}`;
  toggle.title = off ? "switched off: click to switch on" : "switch this task off";
  toggle.addEventListener("change", () => edit(() => api.patchTask(name, toggle.checked)));
  c.append(toggle, text);
  if (k > 0) {
    draggable(c, c, { kind: "task", id: name });
    const up = stepMove(d, name, -1);
    const down = stepMove(d, name, 1);
    c.append(
      button("▲", `move ${name} one level up`, `task-up-${name}`, () => up && taskMove(up.task, up.level, up.index), up !== null),
      button("▼", `move ${name} one level down`, `task-down-${name}`, () => down && taskMove(down.task, down.level, down.index), down !== null),
    );
  }
  return c;
}

function dropTarget(el: HTMLElement, level: number, chips: HTMLElement | null): void {
  registerDrop(
    el,
    (p: Payload) => p.kind === "task" || chips !== null,
    (p: Payload, under: Element) => {
      const d = state.view?.document;
      if (!d) return;
      if (p.kind === "task") {
        const before = under.closest<HTMLElement>(".chip")?.dataset.task ?? null;
        taskMove(p.id, level, dropIndex(d, p.id, level, before));
      } else {
        levelMove(Number(p.id), level);
      }
    },
  );
}

function taskMove(task: string, level: number, index: number | null): void {
  const d = state.view?.document;
  if (!d) return;
  edit(() => api.moveTask(task, level, index), () => moveTask(d, task, level, index));
}

function levelMove(from: number, to: number): void {
  const d = state.view?.document;
  if (!d || from === to) return;
  edit(() => api.moveLevel(from, to), () => moveLevel(d, from, to));
}

function updateViolations(): void {
  const d = state.view?.document;
  const m = state.last;
  if (!d) return;
  for (let k = 1; k < d.levels.length; k++) {
    const el = document.querySelector<HTMLElement>(`[data-testid="violation-${k}"]`);
    if (!el) continue;
    const v = levelViolation(d, k, m?.levels, m?.violations);
    el.className = `viol ${violationClass(v)}`;
    el.textContent = v === undefined ? "–" : v === null ? "no solution" : `ℓ1 ${fmt(v)}`;
    el.title = "live ℓ1 violation of the level (its own units)";
  }
}

function fmt(v: number): string {
  if (v === 0) return "0";
  return Math.abs(v) < 1e-3 || Math.abs(v) >= 1e4 ? v.toExponential(1) : v.toPrecision(3);
}

// ------------------------------------------------------------------ solver panel
/** `answered`: the field whose edit the server just answered; it is overwritten even with the
 * focus. Any other focused field keeps what the user is typing (an earlier edit's answer
 * must not wipe it). */
function renderSolver(answered: string | null = null): void {
  const s = state.solver;
  if (!s) return;
  const set = (id: string, v: string) => {
    const el = $<HTMLInputElement | HTMLSelectElement>(id);
    if (id === answered || document.activeElement !== el) el.value = v;
  };
  set("method", s.method);
  set("regularization", s.regularization);
  set("rate-bound", s.rate_bounds == null ? "" : String(s.rate_bounds));
  set("ts", String(s.Ts));
  $("solver-active").textContent = `${s.active_method} / ${s.active_regularization}`;
}

function solverEdit(field: string, fields: Parameters<typeof api.putSolver>[0]): void {
  edit(async () => {
    state.solver = await api.putSolver(fields);
    const v = await api.stack();
    takeStack(v);
  }).then(() => renderSolver(field)); // accepted or not: show what is in force
}

$<HTMLSelectElement>("method").addEventListener("change", (e) =>
  solverEdit("method", { method: (e.target as HTMLSelectElement).value }),
);
$<HTMLSelectElement>("regularization").addEventListener("change", (e) =>
  solverEdit("regularization", { regularization: (e.target as HTMLSelectElement).value }),
);
$<HTMLInputElement>("rate-bound").addEventListener("change", (e) => {
  const text = (e.target as HTMLInputElement).value.trim();
  const v = text === "" ? null : Number(text);
  if (v !== null && !Number.isFinite(v)) return showError(new Error(`rate bound: not a number: '${text}'`));
  solverEdit("rate-bound", { rate_bounds: v });
});
$<HTMLInputElement>("ts").addEventListener("change", (e) => {
  const v = Number((e.target as HTMLInputElement).value);
  if (!Number.isFinite(v)) return showError(new Error("Ts: not a number"));
  solverEdit("ts", { Ts: v });
});

// ------------------------------------------------------------------ simulation controls
$("sim-pause").addEventListener("click", () =>
  edit(async () => {
    const st = await api.sim(state.last?.paused ? "resume" : "pause");
    setPaused(st.paused);
  }),
);
$("sim-step").addEventListener("click", () => edit(() => api.sim("step")));
$("sim-reset").addEventListener("click", () =>
  edit(async () => {
    await api.sim("reset");
    plots.reset();
  }),
);
$("plots-pause").addEventListener("click", () => {
  plots.paused = !plots.paused;
  $("plots-pause").textContent = plots.paused ? "Unfreeze plots" : "Freeze plots";
});
$<HTMLSelectElement>("preset").addEventListener("change", (e) => {
  const name = (e.target as HTMLSelectElement).value;
  edit(async () => {
    await api.setPreset(name);
    plots.reset();
    await refresh();
    await refreshPresets();
  });
});

function setPaused(paused: boolean): void {
  const b = $("sim-pause");
  b.textContent = paused ? "Resume" : "Pause";
  b.dataset.paused = String(paused);
}

// ------------------------------------------------------------------ scene
const sceneOff = new URLSearchParams(location.search).get("scene") === "0";

function renderScene(url: string | null): void {
  if (sceneOff) url = null;
  if (state.viserUrl === url) return;
  state.viserUrl = url;
  const el = $("scene");
  if (!url) {
    el.innerHTML = `<div class="scene-off">${sceneOff ? "3D scene hidden (?scene=0)" : "3D scene off (the server runs without Viser)"}</div>`;
    return;
  }
  const u = new URL(url, location.href);
  if (["0.0.0.0", "127.0.0.1", "localhost"].includes(u.hostname) && location.hostname !== "")
    u.hostname = location.hostname; // the page's host, so a remote browser reaches the scene
  const frame = document.createElement("iframe");
  frame.src = u.toString();
  frame.title = "3D scene (Viser)";
  el.replaceChildren(frame);
}

// ------------------------------------------------------------------ telemetry
function onTelemetry(m: TelemetryMessage): void {
  state.last = m;
  buf.push(m);
  setPaused(m.paused);
  $("sim-time").textContent = `t = ${m.t.toFixed(2)} s · step ${m.step}`;
  const status = $("solver-status");
  status.textContent = m.status === undefined ? "–" : `${m.status}${m.ok === false ? " (safe stop)" : ""}`;
  status.className = m.status === undefined ? "" : m.status === "optimal" && m.ok !== false ? "ok" : "bad";
  const method = state.solver?.active_method ?? state.solver?.method;
  $("verification").textContent =
    method !== "wlp-adaptive" ? "n/a (wlp-adaptive only)" : m.verification == null ? "not reported" : m.verification;
  $("realtime").textContent = m.realtime_factor == null ? "–" : `${m.realtime_factor.toFixed(2)}×`;
  updateViolations();
  if (m.generation !== state.generation) {
    const first = state.generation === -1;
    state.generation = m.generation;
    if (!first) refreshPresets().catch(() => undefined);
  }
  if (state.pending === 0 && state.view && m.version !== state.view.version) {
    refresh().catch(() => undefined);
  }
}

let ws: WebSocket | null = null;
function connect(): void {
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  ws = new WebSocket(`${proto}//${location.host}/ws/telemetry`);
  ws.onopen = () => {
    state.wsOpen = true;
    updateConnection();
  };
  ws.onmessage = (e) => {
    try {
      onTelemetry(JSON.parse(e.data as string) as TelemetryMessage);
    } catch {
      /* a malformed message: skip it */
    }
  };
  ws.onclose = () => {
    state.wsOpen = false;
    updateConnection();
    window.setTimeout(connect, 1000);
  };
}

async function poll(): Promise<void> {
  try {
    const h = await api.health();
    const wasDown = !state.serverUp;
    setServerUp(true);
    renderScene(h.viser_url);
    if (wasDown || !state.view) {
      await refresh();
      await refreshPresets();
    }
  } catch {
    setServerUp(false);
  }
}

async function main(): Promise<void> {
  plots.start();
  connect();
  await poll();
  window.setInterval(poll, 2000);
}

main();
