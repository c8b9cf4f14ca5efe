// End-to-end: the page at 1280×800 (everything in view) and 900 px wide (one column, the page
// scrolls): no two panels overlap, nothing sticks out sideways, every chart stays in its card.
// Screenshots with the 3D scene go to e2e/artifacts/layout-*.png.
import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";
import { launch } from "./browser.mjs";
import { client, open, overlaps, panelBoxes, plotsMoving, sleep, tid, waitFor } from "./helpers.mjs";
import { ARTIFACTS } from "./helpers.mjs";
import { join } from "node:path";
import { startServer } from "./server.mjs";

let server, browser, page, srv;
const errors = [];

/** Charts (canvases) and the level heads' controls stay inside their boxes. */
async function spills(p) {
  return p.evaluate(() => {
    const out = [];
    const inside = (a, b) => a.left >= b.left - 1 && a.right <= b.right + 1 && a.top >= b.top - 1 && a.bottom <= b.bottom + 1;
    for (const card of document.querySelectorAll(".plot")) {
      const box = card.getBoundingClientRect();
      for (const c of card.querySelectorAll("canvas")) {
        const r = c.getBoundingClientRect();
        if (!inside(r, box)) out.push(`${card.dataset.testid} canvas ${Math.round(r.width)}×${Math.round(r.height)}@${Math.round(r.left)},${Math.round(r.top)} in ${Math.round(box.width)}×${Math.round(box.height)}@${Math.round(box.left)},${Math.round(box.top)}`);
      }
    }
    // inside the stack: level cards and the drop zone for a new level never cover each other
    // (when the levels overflow their scroll box the zone sticks to its bottom, over what is
    // scrolled past it, so that a drop target is always in reach: that is by design)
    const box = document.getElementById("stack");
    const stuck = box.scrollHeight > box.clientHeight + 1 && getComputedStyle(box).overflowY !== "visible";
    const cards = [...document.querySelectorAll(`#stack > .level${stuck ? "" : ", #stack > .new-level"}`)].map((e) => [e.dataset.testid, e.getBoundingClientRect()]);
    for (let i = 0; i < cards.length; i++)
      for (let j = i + 1; j < cards.length; j++) {
        const [[na, a], [nb, b]] = [cards[i], cards[j]];
        if (Math.min(a.right, b.right) - Math.max(a.left, b.left) > 0.5 && Math.min(a.bottom, b.bottom) - Math.max(a.top, b.top) > 0.5) out.push(`${na} × ${nb}`);
      }
    for (const head of document.querySelectorAll(".level-head")) {
      const box = head.getBoundingClientRect();
      for (const c of head.children) if (!inside(c.getBoundingClientRect(), box)) out.push(`${head.parentElement.dataset.testid} ${c.className || c.tagName}`);
    }
    return out;
  });
}

async function check(p, width, height, { inView }) {
  // two frames: resize observers (the charts follow their cards) have run
  await p.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const boxes = await panelBoxes(p);
  assert.ok(boxes.length >= 10, `the panels are there (${boxes.map((b) => b.name)})`);
  assert.deepEqual(overlaps(boxes), [], `no panels overlap at ${width} px`);
  const wide = boxes.filter((b) => b.x < -0.5 || b.x + b.w > width + 0.5).map((b) => b.name);
  assert.deepEqual(wide, [], `nothing sticks out sideways at ${width} px`);
  assert.ok(await p.evaluate(() => document.documentElement.scrollWidth) <= width, "no horizontal scrolling");
  if (inView) {
    const below = boxes.filter((b) => b.y + b.h > height + 0.5).map((b) => b.name);
    assert.deepEqual(below, [], `everything in view at ${width}×${height}`);
  }
  assert.deepEqual(await spills(p), [], "charts and controls inside their boxes");
  return boxes;
}

describe("the layout", { timeout: 150000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer(), launch()]);
    srv = client(server);
    console.log(`# server: ${server.command}`);
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  it("1280×800 with the 3D scene: every panel in view, none overlapping", async () => {
    page = await open(browser, server, { scene: true, errors, width: 1280, height: 800 });
    await page.locator(`${tid("scene")} iframe`).waitFor({ state: "attached" });
    await plotsMoving(page);
    await sleep(2500); // the scene loads, the plots fill
    await check(page, 1280, 800, { inView: true });
    await page.screenshot({ path: join(ARTIFACTS, "layout-1280.png") });
    // the rest without the scene: the same boxes (the grid sizes the scene), faster input
    await page.close();
    page = await open(browser, server, { errors, width: 1280, height: 800 });
  });

  it("1280×800, the busiest state: ghost on, a task form open, a refusal explained", async () => {
    await page.locator(tid("ghost-toggle")).check();
    await waitFor("the ghost on", async () => (await srv.get("/api/ghost")).on);
    await page.locator(tid("palette-frame_position")).click();
    await page.locator(tid("new-task")).waitFor();
    const bar = () => page.locator("header.bar").evaluate((e) => e.getBoundingClientRect().height);
    const barHeight = await bar();
    await page.evaluate(() => {
      document.getElementById("infeasible-rows").hidden = false; // a refusal explained
      // the longest texts the bar shows: it must not grow (a taller bar moves the whole page)
      document.getElementById("solver-status").textContent = "A iteration_limit ⚠";
      document.getElementById("verification").textContent = "slp_fallback";
      document.getElementById("sim-time").textContent = "t = 86400.00 s · step 17280000";
    });
    assert.equal(await bar(), barHeight, "the bar keeps its height with its longest texts");
    const boxes = await check(page, 1280, 800, { inView: true });
    assert.ok(boxes.length);
    const levelsShown = await page.locator(tid("stack")).evaluate((e) => e.getBoundingClientRect().height);
    assert.ok(levelsShown >= 200, `the stack's levels keep room (${levelsShown} px)`);
    await page.screenshot({ path: join(ARTIFACTS, "layout-1280-busy.png") });
    await page.locator(tid("close-editor")).click();
    await page.evaluate(() => (document.getElementById("infeasible-rows").hidden = true));
  });

  it("900 px wide: one column, the page scrolls, nothing overlaps", async () => {
    await page.setViewportSize({ width: 900, height: 800 });
    await sleep(1000); // the plots follow their cards' new sizes
    await check(page, 900, 800, { inView: false });
    await page.screenshot({ path: join(ARTIFACTS, "layout-900.png"), fullPage: true });
    // scrolled to the stack (a sticky element would now cover others)
    await page.locator(tid("level-2")).evaluate((e) => e.scrollIntoView({ block: "center" }));
    await check(page, 900, 800, { inView: false });
    await page.screenshot({ path: join(ARTIFACTS, "layout-900-stack.png") });
    await page.locator(tid("task-velocity_limits")).click();
    await page.locator(tid("task-params-velocity_limits")).waitFor();
    await check(page, 900, 800, { inView: false });
    await page.locator(tid("ghost-toggle")).uncheck();
    assert.deepEqual(errors, [], "no uncaught page errors");
  });
});
