// End-to-end: a real `taskstack serve`, the built page in Debian's headless Chromium.
import assert from "node:assert/strict";
import { mkdirSync } from "node:fs";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";
import { drag, launch } from "./browser.mjs";
import { REPO, getJSON, startServer } from "./server.mjs";

const ARTIFACTS = join(REPO, "webui", "e2e", "artifacts");
mkdirSync(ARTIFACTS, { recursive: true });

let server, browser, page;
const errors = [];

const tid = (id) => `[data-testid="${id}"]`;
const stack = () => getJSON(`${server.url}/api/stack`);
const solver = () => getJSON(`${server.url}/api/solver`);
const levels = (s) => s.document.levels.map((l) => l.tasks.map((t) => t.name));

async function waitFor(what, fn, timeout = 8000) {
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
    await new Promise((r) => setTimeout(r, 100));
  }
}

/** After a reset or preset switch (t starts again at 0): the page has followed it. Measuring
 * "moving on" from a last time sampled before the restart would wait for the new run to
 * overtake the old one. */
async function plotsRestarted(p = page) {
  await waitFor("the plots restarted", async () =>
    Number(await p.locator(tid("plot-violations")).getAttribute("data-last-t")) < 1.0, 10000);
}

/** The plots' last drawn sample time goes on increasing. */
async function plotsMoving(p = page) {
  const lastT = () => p.locator(tid("plot-violations")).getAttribute("data-last-t").then(Number);
  const t1 = await waitFor("plot data", async () => (await lastT()) || false);
  await waitFor("the plots to move on", async () => (await lastT()) > t1 + 0.05, 10000);
  for (const id of ["plot-sparsity", "plot-solve-time", "plot-joint-velocities"]) {
    const n = Number(await p.locator(tid(id)).getAttribute("data-points"));
    assert.ok(n > 0, `${id} has points`);
    assert.ok(await p.locator(`${tid(id)} canvas`).count(), `${id} draws a canvas`);
  }
}

/** `scene`: with the Viser iframe. Its software-rendered WebGL (no GPU here) slows every input
 *  event of the page by seconds on 2 cores, so the interaction tests hide it (?scene=0). */
async function open({ scene = false } = {}) {
  const p = await browser.ctx.newPage();
  p.on("pageerror", (e) => errors.push(e.message));
  await p.goto(server.url + (scene ? "/" : "/?scene=0"));
  await p.locator(tid("level-1")).waitFor({ timeout: 15000 });
  return p;
}

describe("the playground against a real taskstack serve", { timeout: 85000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer(), launch()]);
    console.log(`# server: ${server.command}`);
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  it("shows the stack highest first, level 0 locked, the scene and live plots", async () => {
    page = await open({ scene: true });
    const frame = page.locator(`${tid("scene")} iframe`);
    await frame.waitFor({ state: "attached" });
    assert.equal(new URL(await frame.getAttribute("src")).port, String(server.viserPort));
    const viser = await fetch(await frame.getAttribute("src"));
    assert.equal(viser.status, 200, "the Viser client answers");
    await page.close();
    page = await open();
    const s = await stack();
    const cards = page.locator('[data-testid^="level-"][data-level]');
    assert.equal(await cards.count(), s.document.levels.length);
    for (let k = 0; k < s.document.levels.length; k++) {
      const card = page.locator(tid(`level-${k}`));
      assert.equal(await card.getAttribute("data-name"), s.document.levels[k].name);
      for (const t of levels(s)[k]) assert.equal(await card.locator(tid(`task-${t}`)).count(), 1);
    }
    assert.match(await page.locator(tid("level-0")).innerText(), /hard/);
    assert.match(await page.locator(tid("level-0")).innerText(), /locked/);
    assert.equal(await page.locator(`${tid("level-0")} ${tid("gamma-0")}`).count(), 0);
    assert.equal(await page.locator(`${tid("level-0")} .chip.drag-handle`).count(), 0);
    assert.match(await page.locator(tid("scene")).innerText(), /hidden/);
    await plotsMoving();
    await waitFor("a coloured violation badge", async () =>
      /\b(ok|warn|bad)\b/.test(await page.locator(tid("violation-1")).getAttribute("class")),
    );
  });

  it("drags a task to another level, into a new level, and reorders levels", async () => {
    const s0 = await stack();
    const [name] = levels(s0)[2]; // a task of level 2 → level 1
    await drag(page, page.locator(tid(`task-${name}`)), page.locator(tid("level-1")), { x: 8, y: 6 });
    let s1 = await waitFor("the move in GET /api/stack", async () => {
      const s = await stack();
      return s.version > s0.version && levels(s)[1].includes(name) && s;
    });
    assert.equal(levels(s1)[1].at(-1), name, "dropped on the level: at its end");
    await page.locator(`${tid("level-1")} ${tid(`task-${name}`)}`).waitFor();
    await plotsMoving();

    // reorder inside the level: dropped on the first chip, it goes before it
    const first = levels(s1)[1][0];
    await drag(page, page.locator(tid(`task-${name}`)), page.locator(tid(`task-${first}`)), { x: 6, y: 6 });
    s1 = await waitFor("the reorder", async () => {
      const s = await stack();
      return s.version > s1.version && s;
    });
    assert.deepEqual(levels(s1)[1], [name, ...levels(s0)[1]]);

    // into a new lowest level
    const n = s1.document.levels.length;
    const other = levels(s1)[1][1];
    await drag(page, page.locator(tid(`task-${other}`)), page.locator(tid("new-level")));
    const s2 = await waitFor("a new lowest level", async () => {
      const s = await stack();
      return s.version > s1.version && s;
    });
    assert.deepEqual(levels(s2).at(-1), [other]);
    assert.equal(s2.document.levels.length, n + 1);
    await page.locator(`${tid(`level-${n}`)} ${tid(`task-${other}`)}`).waitFor();

    // a whole level dragged by its header to the top
    const lastName = s2.document.levels[n].name;
    await drag(page, page.locator(`${tid(`level-${n}`)} .level-head`), page.locator(tid("level-1")), { x: 8, y: 6 }, { x: 20, y: 8 });
    const s3 = await waitFor("the level moved to 1", async () => {
      const s = await stack();
      return s.document.levels[1].name === lastName && s;
    });
    assert.deepEqual(levels(s3)[1], [other]);

    // keyboard alternative: ▼ takes the lone task of level 1 down, level 1 disappears
    await page.locator(tid(`task-down-${other}`)).click();
    const s4 = await waitFor("the task moved down", async () => {
      const s = await stack();
      return s.version > s3.version && s;
    });
    assert.equal(s4.document.levels.length, n);
    assert.ok(levels(s4)[1].includes(other));
    await plotsMoving();
  });

  it("changes γ, the method, the regularization and a task switch through the API", async () => {
    await page.locator(tid("gamma-1")).fill("1000");
    await page.locator(tid("gamma-1")).press("Enter");
    await waitFor("γ in GET /api/stack", async () => (await stack()).document.levels[1].gamma === 1000);
    // (dt/none and wlp-adaptive/none run in real time here; slp or hqp with l2 do not)
    await page.locator(tid("method")).selectOption("dt");
    await waitFor("method dt", async () => (await solver()).method === "dt");
    await page.locator(tid("regularization")).selectOption("none");
    await waitFor("regularization none", async () => (await solver()).regularization === "none");
    await page.locator(tid("rate-bound")).fill("40");
    await page.locator(tid("rate-bound")).press("Enter");
    await waitFor("rate bound 40", async () => (await solver()).rate_bounds === 40);
    const lowest = levels(await stack()).at(-1)[0];
    await page.locator(tid(`enable-${lowest}`)).uncheck();
    await waitFor("the task switched off", async () => (await stack()).disabled.includes(lowest));
    await waitFor("solver in use: dt", async () => /dt \/ none/.test(await page.locator(tid("solver-active")).innerText()));
    await plotsMoving();
  });

  it("keeps the state on reload, and a second page sees the first one's edits", async () => {
    const s = await stack();
    await page.reload();
    await page.locator(tid("level-1")).waitFor();
    await waitFor("γ shown after reload", async () => (await page.locator(tid("gamma-1")).inputValue()) === "1000");
    assert.equal(await page.locator(tid("method")).inputValue(), "dt");
    assert.equal(await page.locator(tid("regularization")).inputValue(), "none");
    assert.equal(await page.locator(tid("rate-bound")).inputValue(), "40");
    for (let k = 0; k < s.document.levels.length; k++)
      for (const t of levels(s)[k]) assert.equal(await page.locator(`${tid(`level-${k}`)} ${tid(`task-${t}`)}`).count(), 1);
    assert.equal(await page.locator(tid(`enable-${s.disabled[0]}`)).isChecked(), false);

    const second = await open();
    await page.locator(tid("gamma-2")).fill("42");
    await page.locator(tid("gamma-2")).press("Enter");
    await waitFor("the second page sees γ = 42", async () => (await second.locator(tid("gamma-2")).inputValue()) === "42");
    await second.locator(tid("method")).selectOption("wlp-adaptive");
    await waitFor("the first page sees wlp-adaptive", async () => (await page.locator(tid("method")).inputValue()) === "wlp-adaptive");
    await plotsMoving(second);
    await second.close();
  });

  it("shows a clear message when the server rejects an edit, and keeps the state", async () => {
    const before = await solver();
    await page.locator(tid("ts")).fill("0.0033");
    await page.locator(tid("ts")).press("Enter");
    const banner = page.locator(tid("error"));
    await banner.waitFor({ state: "visible" });
    assert.match(await banner.innerText(), /422.*ts/i);
    await page.screenshot({ path: join(ARTIFACTS, "rejected.png") });
    assert.equal((await solver()).Ts, before.Ts);
    await waitFor("Ts shown back", async () => Number(await page.locator(tid("ts")).inputValue()) === before.Ts);
    await page.locator(tid("gamma-1")).fill("-5");
    await page.locator(tid("gamma-1")).press("Enter");
    assert.match(await banner.innerText(), /γ of level 1 must be a number > 0/);
    await waitFor("γ shown back", async () => (await page.locator(tid("gamma-1")).inputValue()) === "1000");
    assert.equal((await stack()).document.levels[1].gamma, 1000);
  });

  it("pauses, resumes and resets the simulation; takes the screenshot", async () => {
    await page.locator(tid("sim-pause")).click();
    await waitFor("paused", async () => (await getJSON(`${server.url}/api/health`)).paused);
    await waitFor("button says Resume", async () => (await page.locator(tid("sim-pause")).innerText()) === "Resume");
    await page.locator(tid("sim-pause")).click();
    await waitFor("running", async () => !(await getJSON(`${server.url}/api/health`)).paused);
    await page.locator(tid("sim-reset")).click();
    await waitFor("t back near 0", async () => (await getJSON(`${server.url}/api/health`)).t < 1.0);
    await plotsRestarted();
    await plotsMoving();
    const shot = await open({ scene: true });
    try {
      await waitFor("γ 1000 shown", async () => (await shot.locator(tid("gamma-1")).inputValue()) === "1000");
      await shot.waitForTimeout(2500); // the scene loads, the plots fill
      await shot.screenshot({ path: join(ARTIFACTS, "playground.png") });
    } finally {
      await shot.close();
    }
  });

  it("switches the preset", async () => {
    const { presets } = await getJSON(`${server.url}/api/presets`);
    const other = presets.map((p) => p.name).find((n) => n !== "dual_arm_assembly");
    assert.ok(other, "a second preset");
    await page.locator(tid("preset")).selectOption(other);
    await waitFor("the preset in /api/health", async () => (await getJSON(`${server.url}/api/health`)).preset === other, 15000);
    const s = await stack();
    await waitFor("the page shows its stack", async () =>
      (await page.locator(tid("level-1")).getAttribute("data-name")) === s.document.levels[1].name, 10000);
    await plotsRestarted();
    await plotsMoving();
  });

  it("shows a clear message when the server is down", async () => {
    await server.stop();
    const down = page.locator(tid("server-down"));
    await down.waitFor({ state: "visible", timeout: 8000 });
    assert.match(await down.innerText(), /does not answer/);
    assert.match(await page.locator(tid("connection")).innerText(), /down/);
    assert.ok(await page.locator(tid("level-1")).isVisible(), "the last state stays on the page");
    await page.screenshot({ path: join(ARTIFACTS, "server-down.png") });
    assert.deepEqual(errors, [], "no uncaught page errors");
  });
});
