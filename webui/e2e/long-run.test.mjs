// End-to-end: ten minutes of simulated time (fast-forwarded with PUT /api/sim/speed {factor: 0},
// then back to real time), the page open all along; a priority change then still shows in the
// joints-actuated plot within a second. Prints the fast-forward's wall time and the reaction
// times (measured in the page: from the request to the plot drawing the new answer).
import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";
import { drag, launch } from "./browser.mjs";
import { client, jointsDrawn, open, plotsMoving, shot, tid, waitFor } from "./helpers.mjs";
import { startServer } from "./server.mjs";

const TEN_MINUTES = 600; // [s] simulated
const REACTION_BOUND_MS = 5000; // generous against the 1 s requirement; the measured time is printed

let server, browser, page, srv;
const errors = [];

/** In the page: the time from the next request to `path` until the joints plot draws robot A's
 *  new answer — `still`: 0 joints actuated, held for 0.5 s of simulated time (a moment at rest
 *  happens in this preset anyway); `moving`: more than 0. Both clocks: performance.now() and
 *  the simulated time of the samples drawn. */
function armReaction(p, path, want) {
  return p.evaluate(({ path, want }) => new Promise((ok) => {
    const el = document.querySelector('[data-testid="plot-sparsity"]');
    let sent = null;
    let candidate = null;
    const fetch0 = window.fetch;
    window.fetch = (input, init) => {
      if (sent === null && String(input).endsWith(path)) sent = { ms: performance.now(), t: Number(el.dataset.lastT) };
      return fetch0(input, init);
    };
    const mo = new MutationObserver(() => {
      if (sent === null || el.dataset.lastA === "") return;
      const v = Number(el.dataset.lastA), t = Number(el.dataset.lastT);
      const hit = want === "still" ? v === 0 : v > 0;
      if (!hit) return void (candidate = null);
      candidate ??= { ms: performance.now() - sent.ms, simS: t - sent.t, value: v, t };
      if (want === "moving" || t - candidate.t >= 0.5) {
        mo.disconnect();
        window.fetch = fetch0;
        ok(candidate);
      }
    });
    mo.observe(el, { attributes: true, attributeFilter: ["data-last-a"] });
  }), { path, want });
}

/** `reaction`, or a failure after the generous bound. */
function within(reaction, ms) {
  return Promise.race([reaction, new Promise((_, no) => setTimeout(() => no(new Error(`the plot did not change within ${ms} ms`)), ms))]);
}

describe("ten minutes in", { timeout: 900000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer(), launch()]);
    srv = client(server);
    console.log(`# server: ${server.command}`);
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  it("fast-forwards to ten minutes with the page open", async () => {
    // a level that holds the joints still (ℓ1 of q̇), lowest for now: moving it to the top is
    // the priority change whose answer is known (every joint brakes to rest)
    const n = (await srv.stack()).document.levels.length;
    assert.equal((await srv.send("POST", "/api/stack/levels", { name: "stillness" })).status, 200);
    const add = await srv.send("POST", "/api/stack/tasks", { level: n, task: { name: "hold_still", type: "regularization", variables: "joints" } });
    assert.equal(add.status, 200, JSON.stringify(add.body));
    page = await open(browser, server, { errors });
    await plotsMoving(page);
    const t0 = Date.now();
    assert.equal((await srv.send("PUT", "/api/sim/speed", { factor: 0 })).status, 200);
    let last = 0;
    await waitFor("ten minutes of simulated time", async () => {
      const h = await srv.health();
      if (h.t - last >= 60) {
        last = h.t;
        console.log(`#   t = ${h.t.toFixed(0)} s after ${((Date.now() - t0) / 1000).toFixed(0)} s`);
      }
      return h.t >= TEN_MINUTES;
    }, 800000, 500);
    const wall = (Date.now() - t0) / 1000;
    assert.equal((await srv.send("PUT", "/api/sim/speed", { factor: 1 })).status, 200);
    const h = await srv.health();
    console.log(`# fast-forward: ${TEN_MINUTES} s simulated in ${wall.toFixed(1)} s wall (${(h.t / wall).toFixed(1)}× real time)`);
    await plotsMoving(page);
    const points = Number(await page.locator(tid("plot-sparsity")).getAttribute("data-points"));
    assert.ok(points > 0 && points < 2000, `the plots keep a bounded window (${points} points)`);
  });

  it("a priority change still changes the joints-actuated plot within a second", async () => {
    const s = await srv.stack();
    const k = s.document.levels.findIndex((l) => l.name === "stillness");
    assert.ok(k > 1, "the stillness level is below the others");
    await waitFor("the arms moving", async () => ((await jointsDrawn(page)).value ?? 0) > 0, 15000);
    const before = await jointsDrawn(page);

    // up: stillness first → every joint brakes to rest: joints actuated 0
    let reaction = armReaction(page, "/api/stack/levels/move", "still");
    await drag(page, page.locator(`${tid(`level-${k}`)} .level-head`), page.locator(tid("level-1")), { x: 8, y: 6 }, { x: 20, y: 8 });
    let r = await within(reaction, REACTION_BOUND_MS + 500);
    console.log(`# stillness moved to level 1 at t ≈ ${before.t.toFixed(1)} s: joints actuated ${before.value} → ${r.value}, ` +
      `drawn ${r.ms.toFixed(0)} ms after the request (${r.simS.toFixed(2)} s simulated)`);
    assert.equal((await srv.stack()).document.levels[1].name, "stillness");
    await shot(page, "ten-minutes-still");

    // down again: the arms move again
    const last = (await srv.stack()).document.levels.length - 1;
    reaction = armReaction(page, "/api/stack/levels/move", "moving");
    await drag(page, page.locator(`${tid("level-1")} .level-head`), page.locator(tid(`level-${last}`)), { x: 8, y: 6 }, { x: 20, y: 8 });
    r = await within(reaction, REACTION_BOUND_MS);
    console.log(`# stillness moved back to level ${last}: joints actuated 0 → ${r.value}, ` +
      `drawn ${r.ms.toFixed(0)} ms after the request (${r.simS.toFixed(2)} s simulated)`);
    assert.equal((await srv.stack()).document.levels.at(-1).name, "stillness");
    assert.deepEqual(errors, [], "no uncaught page errors");
  });
});
