// End-to-end: `taskstack serve --sessions 2` — two browsers (two contexts, their own cookies)
// get a simulation each, edit their stacks independently; a third is told all are in use.
import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";
import { chromium } from "playwright-core";
import { CHROMIUM } from "./browser.mjs";
import { levels, tid, waitFor } from "./helpers.mjs";
import { getJSON, send, startServer } from "./server.mjs";

let server, browser;
const visitors = []; // { ctx, page, base }: base is the session's URL, `${url}/s/{id}/`

/** A new browser context (a visitor) on the playground; its page once the stack shows. */
async function visit() {
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page = await ctx.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.goto(`${server.url}/?scene=0`);
  await page.locator(tid("level-1")).waitFor({ timeout: 40000 }); // the child starts first
  const url = new URL(page.url());
  assert.match(url.pathname, /^\/s\/[\w-]+\/$/, "the page moved to its session's path");
  assert.equal(url.search, "?scene=0", "the query went along");
  const v = { ctx, page, errors, base: `${server.url}${url.pathname}` };
  visitors.push(v);
  return v;
}

describe("one simulation per visitor (--sessions 2)", { timeout: 180000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([
      startServer({ sessions: 2 }),
      chromium.launch({ executablePath: CHROMIUM, headless: true,
        args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"] }),
    ]);
    console.log(`# server: ${server.command}`);
  });

  after(async () => {
    for (const v of visitors) await v.ctx.close();
    await browser?.close();
    const code = await server?.stop();
    assert.equal(code, 0, `the front stopped cleanly:\n${server?.log()}`);
  });

  it("gives two browsers two sessions whose stacks are edited independently", async () => {
    const a = await visit();
    const b = await visit();
    assert.notEqual(a.base, b.base);
    assert.deepEqual(await getJSON(`${server.url}/api/sessions`), { limit: 2, active: 2, idle_timeout_s: 300 });
    const before = await getJSON(`${b.base}api/stack`);
    const lowest = levels(before).at(-1)[0];
    // an edit in A's page: A's simulation has it, B's does not (in its API nor its page)
    await a.page.locator(tid(`enable-${lowest}`)).uncheck();
    await waitFor("A's task switched off", async () => (await getJSON(`${a.base}api/stack`)).disabled.includes(lowest));
    const other = await getJSON(`${b.base}api/stack`);
    assert.equal(other.version, before.version, "B's stack did not change");
    assert.ok(!other.disabled.includes(lowest));
    assert.equal(await b.page.locator(tid(`enable-${lowest}`)).isChecked(), true);
    // and an edit in B's page stays in B
    await b.page.locator(tid("gamma-1")).fill("1234");
    await b.page.locator(tid("gamma-1")).press("Enter");
    await waitFor("B's γ", async () => (await getJSON(`${b.base}api/stack`)).document.levels[1].gamma === 1234);
    assert.notEqual((await getJSON(`${a.base}api/stack`)).document.levels[1].gamma, 1234);
    // each page's telemetry is its own session's
    const [ha, hb] = await Promise.all([getJSON(`${a.base}api/health`), getJSON(`${b.base}api/health`)]);
    assert.equal(ha.telemetry_clients, 1);
    assert.equal(hb.telemetry_clients, 1);
    for (const v of [a, b]) assert.deepEqual(v.errors, []);
  });

  it("tells a third browser that all sessions are in use (503, Retry-After)", async () => {
    const ctx = await browser.newContext();
    const page = await ctx.newPage();
    const reply = await page.goto(`${server.url}/`);
    assert.equal(reply.status(), 503);
    assert.equal(reply.headers()["retry-after"], "120");
    assert.match(await page.locator("h1").innerText(), /All 2 sessions are in use/);
    await ctx.close();
    const api = await send(`${server.url}/s/nosuch/api/stack`, "GET");
    assert.equal(api.status, 404);
  });

  it("gives a browser coming back its own session, not another's", async () => {
    const [a, b] = visitors;
    await a.page.goto(`${server.url}/?scene=0`);
    await a.page.locator(tid("level-1")).waitFor({ timeout: 15000 });
    assert.equal(`${server.url}${new URL(a.page.url()).pathname}`, a.base);
    await b.page.goto(`${a.base}?scene=0`); // B follows A's link: B stays in its own session
    await b.page.locator(tid("level-1")).waitFor({ timeout: 15000 });
    assert.equal(`${server.url}${new URL(b.page.url()).pathname}`, b.base);
  });
});
