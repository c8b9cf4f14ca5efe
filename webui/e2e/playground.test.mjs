// End-to-end: a real `taskstack serve`, the built page in Debian's headless Chromium — the
// basics: the stack, drag and drop, solver settings, reload, refusals, sim controls, presets.
import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";
import { drag, launch } from "./browser.mjs";
import { client, levels, open, plotsMoving, plotsRestarted, shot, tid, waitFor } from "./helpers.mjs";
import { startServer } from "./server.mjs";

let server, browser, page, srv;
const errors = [];

describe("the playground against a real taskstack serve", { timeout: 120000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer(), launch()]);
    srv = client(server);
    console.log(`# server: ${server.command}`);
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  it("shows the stack highest first, level 0 locked, the scene and live plots", async () => {
    page = await open(browser, server, { scene: true, errors });
    const frame = page.locator(`${tid("scene")} iframe`);
    await frame.waitFor({ state: "attached" });
    assert.equal(new URL(await frame.getAttribute("src")).port, String(server.viserPort));
    const viser = await fetch(await frame.getAttribute("src"));
    assert.equal(viser.status, 200, "the Viser client answers");
    await page.close();
    page = await open(browser, server, { errors });
    const s = await srv.stack();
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
    // the method lists come from GET /api/solver/options, not from the page
    const options = await srv.get("/api/solver/options");
    const offered = (id) => page.locator(`${tid(id)} option`).evaluateAll((os) => os.map((o) => o.value));
    await waitFor("the methods offered", async () => (await offered("method")).length > 0);
    assert.deepEqual(await offered("method"), options.methods);
    assert.deepEqual(await offered("regularization"), options.regularizations);
    assert.deepEqual(await offered("qp-backend"), options.qp_backends);
    assert.deepEqual(await offered("ghost-method"), options.methods);
    await plotsMoving(page);
    await waitFor("a coloured violation badge", async () =>
      /\b(ok|warn|bad)\b/.test(await page.locator(tid("violation-1")).getAttribute("class")),
    );
  });

  it("drags a task to another level, into a new level, and reorders levels", async () => {
    const s0 = await srv.stack();
    const [name] = levels(s0)[2]; // a task of level 2 → level 1
    await drag(page, page.locator(tid(`task-${name}`)), page.locator(tid("level-1")), { x: 8, y: 6 });
    let s1 = await waitFor("the move in GET /api/stack", async () => {
      const s = await srv.stack();
      return s.version > s0.version && levels(s)[1].includes(name) && s;
    });
    assert.equal(levels(s1)[1].at(-1), name, "dropped on the level: at its end");
    await page.locator(`${tid("level-1")} ${tid(`task-${name}`)}`).waitFor();

    // reorder inside the level: dropped on the first chip, it goes before it
    const first = levels(s1)[1][0];
    await drag(page, page.locator(tid(`task-${name}`)), page.locator(tid(`task-${first}`)), { x: 6, y: 6 });
    s1 = await waitFor("the reorder", async () => {
      const s = await srv.stack();
      return s.version > s1.version && s;
    });
    assert.deepEqual(levels(s1)[1], [name, ...levels(s0)[1]]);

    // into a new lowest level
    const n = s1.document.levels.length;
    const other = levels(s1)[1][1];
    await drag(page, page.locator(tid(`task-${other}`)), page.locator(tid("new-level")));
    const s2 = await waitFor("a new lowest level", async () => {
      const s = await srv.stack();
      return s.version > s1.version && s;
    });
    assert.deepEqual(levels(s2).at(-1), [other]);
    assert.equal(s2.document.levels.length, n + 1);
    await page.locator(`${tid(`level-${n}`)} ${tid(`task-${other}`)}`).waitFor();

    // a whole level dragged by its header to the top
    const lastName = s2.document.levels[n].name;
    await drag(page, page.locator(`${tid(`level-${n}`)} .level-head`), page.locator(tid("level-1")), { x: 8, y: 6 }, { x: 20, y: 8 });
    const s3 = await waitFor("the level moved to 1", async () => {
      const s = await srv.stack();
      return s.document.levels[1].name === lastName && s;
    });
    assert.deepEqual(levels(s3)[1], [other]);

    // keyboard alternative: ▼ takes the lone task of level 1 down; the server drops the empty level
    await page.locator(`${tid("level-1")} ${tid(`task-${other}`)}`).waitFor(); // the page shows s3
    await page.locator(tid(`task-down-${other}`)).click();
    const s4 = await waitFor("the task moved down", async () => {
      const s = await srv.stack();
      return s.version > s3.version && s;
    });
    assert.equal(s4.document.levels.length, n);
    assert.ok(levels(s4)[1].includes(other));
    await plotsMoving(page);
  });

  it("changes γ, the method, the regularization and a task switch through the API", async () => {
    await page.locator(tid("gamma-1")).fill("1000");
    await page.locator(tid("gamma-1")).press("Enter");
    await waitFor("γ in GET /api/stack", async () => (await srv.stack()).document.levels[1].gamma === 1000);
    // (dt/none and wlp-adaptive/none run in real time here; slp or hqp with l2 do not)
    await page.locator(tid("method")).selectOption("dt");
    await waitFor("method dt", async () => (await srv.solver()).method === "dt");
    await page.locator(tid("regularization")).selectOption("none");
    await waitFor("regularization none", async () => (await srv.solver()).regularization === "none");
    await page.locator(tid("rate-bound")).fill("40");
    await page.locator(tid("rate-bound")).press("Enter");
    await waitFor("rate bound 40", async () => (await srv.solver()).rate_bound === 40);
    const lowest = levels(await srv.stack()).at(-1)[0];
    await page.locator(tid(`enable-${lowest}`)).uncheck();
    await waitFor("the task switched off", async () => (await srv.stack()).disabled.includes(lowest));
    await waitFor("solver shown: dt", async () => /dt · none/.test(await page.locator(tid("solver-active")).innerText()));
    await plotsMoving(page);
  });

  it("keeps the state on reload, and a second page sees the first one's edits", async () => {
    const s = await srv.stack();
    await page.reload();
    await page.locator(tid("level-1")).waitFor();
    await waitFor("γ shown after reload", async () => (await page.locator(tid("gamma-1")).inputValue()) === "1000");
    await waitFor("method shown after reload", async () => (await page.locator(tid("method")).inputValue()) === "dt");
    assert.equal(await page.locator(tid("regularization")).inputValue(), "none");
    assert.equal(await page.locator(tid("rate-bound")).inputValue(), "40");
    for (let k = 0; k < s.document.levels.length; k++)
      for (const t of levels(s)[k]) assert.equal(await page.locator(`${tid(`level-${k}`)} ${tid(`task-${t}`)}`).count(), 1);
    assert.equal(await page.locator(tid(`enable-${s.disabled[0]}`)).isChecked(), false);

    const second = await open(browser, server, { errors });
    await page.locator(tid("gamma-2")).fill("42");
    await page.locator(tid("gamma-2")).press("Enter");
    await waitFor("the second page sees γ = 42", async () => (await second.locator(tid("gamma-2")).inputValue()) === "42");
    await second.locator(tid("method")).selectOption("wlp-adaptive");
    await waitFor("the first page sees wlp-adaptive", async () => (await page.locator(tid("method")).inputValue()) === "wlp-adaptive");
    await plotsMoving(second);
    await second.close();
  });

  it("shows a clear message when the server rejects an edit, and keeps the state", async () => {
    const before = await srv.solver();
    await page.locator(tid("ts")).fill("0.0033");
    await page.locator(tid("ts")).press("Enter");
    const banner = page.locator(tid("error"));
    await banner.waitFor({ state: "visible" });
    assert.match(await banner.innerText(), /422.*ts/i);
    await shot(page, "rejected");
    assert.equal((await srv.solver()).ts, before.ts);
    await waitFor("ts shown back", async () => Number(await page.locator(tid("ts")).inputValue()) === before.ts);
    await page.locator(tid("gamma-1")).fill("-5");
    await page.locator(tid("gamma-1")).press("Enter");
    assert.match(await banner.innerText(), /γ of level 1 must be a number > 0/);
    await waitFor("γ shown back", async () => (await page.locator(tid("gamma-1")).inputValue()) === "1000");
    assert.equal((await srv.stack()).document.levels[1].gamma, 1000);
  });

  it("pauses, resumes and resets the simulation; takes the screenshot", async () => {
    await page.locator(tid("sim-pause")).click();
    await waitFor("paused", async () => (await srv.health()).paused);
    await waitFor("button says Resume", async () => (await page.locator(tid("sim-pause")).innerText()) === "Resume");
    await page.locator(tid("sim-pause")).click();
    await waitFor("running", async () => !(await srv.health()).paused);
    await page.locator(tid("sim-reset")).click();
    await waitFor("t back near 0", async () => (await srv.health()).t < 1.0);
    await plotsRestarted(page);
    await plotsMoving(page);
    const withScene = await open(browser, server, { scene: true, errors });
    try {
      await waitFor("γ 1000 shown", async () => (await withScene.locator(tid("gamma-1")).inputValue()) === "1000");
      await withScene.waitForTimeout(2500); // the scene loads, the plots fill
      await shot(withScene, "playground");
    } finally {
      await withScene.close();
    }
  });

  it("picks a robot: presets grouped by model", async () => {
    const { presets } = await srv.get("/api/presets");
    const groups = await page.locator(`${tid("preset")} optgroup`).evaluateAll((gs) =>
      gs.map((g) => [g.dataset.model, [...g.querySelectorAll("option")].map((o) => o.value)]));
    const models = [...new Set(presets.map((p) => p.model))];
    assert.deepEqual(groups.map(([m]) => m), models);
    for (const [m, names] of groups) assert.deepEqual(names, presets.filter((p) => p.model === m).map((p) => p.name));
    const other = presets.map((p) => p.name).find((n) => n !== "dual_arm_assembly");
    await page.locator(tid("robot")).selectOption(other); // the label picks its select
    await waitFor("the preset in /api/health", async () => (await srv.health()).preset === other, 15000);
    const s = await srv.stack();
    await waitFor("the page shows its stack", async () =>
      (await page.locator(tid("level-1")).getAttribute("data-name")) === s.document.levels[1].name, 10000);
    assert.equal(await page.locator(tid("robot")).getAttribute("data-model"), presets.find((p) => p.name === other).model);
    await plotsRestarted(page);
    await plotsMoving(page);
  });

  it("shows a clear message when the server is down", async () => {
    await server.stop();
    const down = page.locator(tid("server-down"));
    await down.waitFor({ state: "visible", timeout: 8000 });
    assert.match(await down.innerText(), /does not answer/);
    assert.match(await page.locator(tid("connection")).innerText(), /down/);
    assert.ok(await page.locator(tid("level-1")).isVisible(), "the last state stays on the page");
    await shot(page, "server-down");
    assert.deepEqual(errors, [], "no uncaught page errors");
  });
});
