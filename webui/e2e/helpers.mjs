// Shared by the end-to-end tests: waiting, opening the page, the plots following, screenshots.
import assert from "node:assert/strict";
import { mkdirSync } from "node:fs";
import { join } from "node:path";
import { REPO, getJSON, send } from "./server.mjs";

export const ARTIFACTS = join(REPO, "webui", "e2e", "artifacts");
mkdirSync(ARTIFACTS, { recursive: true });

export const tid = (id) => `[data-testid="${id}"]`;
export const levels = (s) => s.document.levels.map((l) => (l.tasks ?? []).map((t) => t.name));
export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** Poll `fn` until it returns something truthy (returned), or fail naming `what`. */
export async function waitFor(what, fn, timeout = 8000, every = 100) {
  const t0 = Date.now();
  let last;
  for (;;) {
    try {
      last = await fn();
      if (last) return last;
    } catch (e) {
      last = e;
    }
    if (Date.now() - t0 > timeout) assert.fail(`timed out waiting for ${what} (last: ${last})`);
    await sleep(every);
  }
}

/** The REST API of a running server, for arranging and checking state. */
export function client(server) {
  const u = (p) => `${server.url}${p}`;
  return {
    get: (p) => getJSON(u(p)),
    send: (method, p, body) => send(u(p), method, body),
    stack: () => getJSON(u("/api/stack")),
    solver: () => getJSON(u("/api/solver")),
    health: () => getJSON(u("/api/health")),
    /** load a preset and wait until the stream and the stack are its own */
    async preset(name) {
      const r = await send(u("/api/session/preset"), "POST", { name });
      assert.equal(r.status, 200, `preset ${name}: ${JSON.stringify(r.body)}`);
      await waitFor(`preset ${name} in force`, async () => (await getJSON(u("/api/health"))).preset === name, 15000);
      return r.body;
    },
  };
}

/** A new page of the playground; `scene`: with the Viser iframe. Its software-rendered WebGL (no
 *  GPU here) slows every input event of the page by seconds on 2 cores, so the interaction tests
 *  hide it (?scene=0) and the screenshots show it. */
export async function open(browser, server, { scene = false, errors = [], width, height } = {}) {
  const p = await browser.ctx.newPage();
  if (width && height) await p.setViewportSize({ width, height });
  p.on("pageerror", (e) => errors.push(e.message));
  await p.goto(server.url + (scene ? "/" : "/?scene=0"));
  await p.locator(tid("level-1")).waitFor({ timeout: scene ? 40000 : 15000 }); // the scene's WebGL shares the page's thread
  return p;
}

export async function shot(page, name) {
  const path = join(ARTIFACTS, `${name}.png`);
  await page.screenshot({ path });
  return path;
}

const lastT = (p) => p.locator(tid("plot-violations")).getAttribute("data-last-t").then(Number);

/** After a reset or preset switch (t starts again at 0): the page has followed it. */
export async function plotsRestarted(p) {
  await waitFor("the plots restarted", async () => (await lastT(p)) < 1.0, 10000);
}

/** The plots' last drawn sample time goes on increasing, and every plot draws. */
export async function plotsMoving(p) {
  const t1 = await waitFor("plot data", async () => (await lastT(p)) || false);
  await waitFor("the plots to move on", async () => (await lastT(p)) > t1 + 0.05, 10000);
  for (const id of ["plot-sparsity", "plot-solve-time", "plot-joint-velocities"]) {
    const n = Number(await p.locator(tid(id)).getAttribute("data-points"));
    assert.ok(n > 0, `${id} has points`);
    assert.ok(await p.locator(`${tid(id)} canvas`).count(), `${id} draws a canvas`);
  }
}

/** The last joints-actuated value the page drew, and the sample time it belongs to. */
export async function jointsDrawn(p, robot = "a") {
  const el = p.locator(tid("plot-sparsity"));
  const [v, t] = await Promise.all([el.getAttribute(robot === "a" ? "data-last-a" : "data-last-b"), el.getAttribute("data-last-t")]);
  return { value: v === "" || v === null ? null : Number(v), t: Number(t) };
}

/** Bounding boxes of the page's panels ([data-panel]) that are shown. */
export async function panelBoxes(p) {
  return p.evaluate(() =>
    [...document.querySelectorAll("[data-panel]")]
      .map((el) => {
        const r = el.getBoundingClientRect();
        return { name: el.getAttribute("data-panel"), x: r.x + scrollX, y: r.y + scrollY, w: r.width, h: r.height };
      })
      .filter((b) => b.w > 0 && b.h > 0),
  );
}

/** Pairs of boxes that overlap by more than `tol` px in both directions. */
export function overlaps(boxes, tol = 0.5) {
  const out = [];
  for (let i = 0; i < boxes.length; i++)
    for (let j = i + 1; j < boxes.length; j++) {
      const a = boxes[i], b = boxes[j];
      const dx = Math.min(a.x + a.w, b.x + b.w) - Math.max(a.x, b.x);
      const dy = Math.min(a.y + a.h, b.y + b.h) - Math.max(a.y, b.y);
      if (dx > tol && dy > tol) out.push(`${a.name} × ${b.name}`);
    }
  return out;
}

/** JSON with sorted keys: documents compared whatever their key order. */
export function canonical(v) {
  return JSON.stringify(v, (_k, x) =>
    x && typeof x === "object" && !Array.isArray(x) ? Object.fromEntries(Object.entries(x).sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0))) : x);
}
