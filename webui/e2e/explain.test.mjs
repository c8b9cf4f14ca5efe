// End-to-end, the page explains itself and answers the keyboard, against a real `taskstack
// serve`: the top bar's description and phase follow the telemetry, the help panel, a chip
// dragged by its left edge, the robot's frames as a list with targets from the current pose,
// redo, and the shortcuts. Screenshots go to e2e/artifacts/.
import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";
import { drag, launch } from "./browser.mjs";
import { client, levels, open, shot, sleep, tid, waitFor } from "./helpers.mjs";
import { startServer } from "./server.mjs";

let server, browser, page, srv;
const errors = [];

/** The top bar's phase as the page shows it, with the telemetry time it was drawn for. */
const phaseShown = () =>
  page.locator(tid("phase")).evaluate((el) => ({ text: el.textContent, kind: el.dataset.kind, index: Number(el.dataset.index), t: Number(el.dataset.t), hidden: el.hidden }));
const gamma = async (k) => (await srv.stack()).document.levels[k].gamma ?? null;
const health = () => srv.health();

describe("the page explains itself and answers the keyboard", { timeout: 240000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer({ preset: "didactical" }), launch()]);
    srv = client(server);
    console.log(`# server: ${server.command}`);
    page = await open(browser, server, { errors, width: 1440, height: 900 });
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
    assert.deepEqual(errors, [], "no page errors");
  });

  it("the top bar shows the preset's description and the segment in force, in step with the telemetry", async () => {
    const presets = await srv.get("/api/presets");
    const desc = presets.presets.find((p) => p.name === "didactical").description;
    await waitFor("the description", async () => (await page.locator(tid("preset-description")).innerText()) === desc);
    await srv.send("POST", "/api/sim/reset");
    const starts = [0, 1, 2, 3]; // the didactical timeline's t_start [s]
    const ts = 0.005;
    const expected = (t) => starts.filter((s) => s <= t + 1e-9).length; // 1-based
    const seen = new Set();
    const t0 = Date.now();
    while (Date.now() - t0 < 6000) {
      const p = await phaseShown();
      if (p.kind === "segment") {
        // the segment of the last step run: at a switch time that step is the one before it
        assert.ok(p.index === expected(p.t) || p.index === expected(p.t - ts), `t = ${p.t}: segment ${p.index}, expected ${expected(p.t)} (${p.text})`);
        seen.add(p.index);
        if (p.t >= 3.3 && p.t < 3.5) {
          assert.match(p.text, /^segment 4\/4 · from 3 s · vy_zero ≻ vx_stretch$/, "t ≈ 3.38 s: the fourth segment, not one behind");
          await shot(page, "explain-topbar-segment");
        }
      }
      if (seen.has(4) && p.t > 3.6) break;
      await sleep(120);
    }
    assert.deepEqual([...seen].sort(), [1, 2, 3, 4], "every segment was shown");
  });

  it("the dual-arm preset's top bar names its assembly cycle", async () => {
    await srv.preset("dual_arm_assembly");
    const desc = (await srv.get("/api/presets")).presets.find((p) => p.name === "dual_arm_assembly").description;
    await waitFor("its description", async () => (await page.locator(tid("preset-description")).innerText()) === desc, 10000);
    await waitFor("the cycle", async () => {
      const p = await phaseShown();
      return p.kind === "cycle" && !p.hidden && /^cycle \d+ · (assembling|returning)/.test(p.text);
    }, 10000);
    const p = await phaseShown();
    const half = Math.floor(p.t / 5 + 1e-9);
    assert.equal(p.index, Math.floor(half / 2) + 1);
    assert.match(p.text, half % 2 === 0 ? /assembling/ : /returning/);
  });

  it("numbers read as what they mean, badges are never cut off, a level keeps its colour after a reload", async () => {
    const solver = await srv.solver();
    if (solver.rate_bound != null)
      await waitFor("the rate bound to 3 digits", async () => (await page.locator(tid("rate-bound")).inputValue()) === String(Number(solver.rate_bound.toPrecision(3))));
    const colours = () => page.evaluate(() => Object.fromEntries([...document.querySelectorAll("#stack > .level")].map((e) => [e.dataset.name, e.style.getPropertyValue("--level-color")])));
    const before = await colours();
    await page.reload();
    await page.locator(tid("level-1")).waitFor({ timeout: 15000 });
    assert.deepEqual(await colours(), before, "the same colours by name after a reload");
    // the longest texts of the status badges fit their boxes
    const cut = await page.evaluate(() => {
      document.getElementById("solver-status").textContent = "A iteration_limit ⚠";
      document.getElementById("verification").textContent = "slp_fallback";
      const box = document.querySelector(".a-status").getBoundingClientRect();
      return ["solver-status", "verification", "realtime"].filter((id) => {
        const el = document.getElementById(id);
        const r = el.getBoundingClientRect();
        return el.scrollWidth > el.clientWidth + 1 || r.right > box.right + 0.5;
      });
    });
    assert.deepEqual(cut, [], "no badge cut off");
  });

  it("the help panel explains the ideas and every method, links the letter and lists the keys", async () => {
    await page.locator(tid("help-button")).click();
    const help = page.locator(tid("help"));
    await help.waitFor({ state: "visible" });
    try {
      await helpSays(help);
    } finally {
      await page.keyboard.press("Escape"); // a modal left open would block the next tests
    }
    await help.waitFor({ state: "hidden" });
    // the method list's tooltips say the same
    assert.equal(await page.locator(`${tid("method")} option[value="wlp"]`).getAttribute("title"), await page.locator(tid("help-method-wlp")).textContent());
    // and the ? key opens it too
    await page.keyboard.press("?");
    await help.waitFor({ state: "visible" });
    await page.keyboard.press("Escape");
    await help.waitFor({ state: "hidden" });
  });

  async function helpSays(help) {
    const text = await help.innerText();
    for (const term of ["Level", "γ", "Rate bound", "Regularisation", "Keyboard"]) assert.ok(text.includes(term), `help names ${term}`);
    const { methods } = await srv.get("/api/solver/options");
    for (const m of methods) {
      const dd = await page.locator(tid(`help-method-${m}`)).innerText();
      const sentences = dd.split(/(?<=[.!?])\s+/).filter((s) => s.trim());
      assert.equal(sentences.length, 2, `${m} in two sentences: ${dd}`);
    }
    for (const id of ["help-level", "help-γ", "help-rate", "help-regularisation"]) {
      const dd = await page.locator(tid(id)).innerText();
      assert.equal(dd.split(/(?<=[.!?])\s+/).filter((s) => s.trim()).length, 2, `${id} in two sentences`);
    }
    const link = page.locator(tid("help-letter"));
    assert.match(await link.innerText(), /Weighted Method for Fast Resolution of Strictly Hierarchical/);
    assert.match(await link.getAttribute("href"), /^https:\/\//);
    const keys = await page.locator(tid("help-shortcuts")).innerText();
    for (const k of ["Space", "S", "Ctrl+Z", "Ctrl+Shift+Z", "R", "C"]) assert.ok(keys.includes(k), `the keys list ${k}`);
    await shot(page, "explain-help");
  }

  it("a chip drags from its left edge; the editor then names its new level", async () => {
    const s0 = await srv.stack();
    const d = s0.document;
    const k = d.levels.findIndex((l, i) => i > 0 && l.tasks.length > 0);
    const name = d.levels[k].tasks[0].name;
    const to = k + 1 < d.levels.length ? k + 1 : k - 1;
    await page.locator(tid(`task-${name}`)).click(); // its parameters
    const where = page.locator(tid(`task-level-${name}`));
    await waitFor("the editor names its level", async () => (await where.innerText()).includes(`level ${k} · ${d.levels[k].name}`));
    const chip = page.locator(tid(`task-${name}`));
    const box = await chip.boundingBox();
    // the press lands on the chip's left edge, where the checkbox used to be hit
    assert.equal(await page.evaluate(([x, y]) => document.elementFromPoint(x, y)?.closest("input") === null, [box.x + 2, box.y + box.height / 2]), true, "the left edge is not the checkbox");
    await drag(page, chip, page.locator(tid(`level-${to}`)), { x: 8, y: 6 }, { x: 2, y: box.height / 2 });
    await waitFor("the move in force", async () => levels(await srv.stack())[to].includes(name), 8000);
    const d1 = (await srv.stack()).document;
    await waitFor("the editor names the new level", async () => (await where.innerText()).includes(`level ${to} · ${d1.levels[to].name}`), 5000);
    assert.equal((await srv.stack()).document.levels[k].tasks.some((t) => t.name === name), false);
    await page.locator(tid("close-editor")).click();
  });

  it("the task form lists the robot's frames and starts a target where the frame is now", async () => {
    await srv.send("POST", "/api/sim/pause");
    await sleep(200);
    const { frames } = await srv.get("/api/robot/frames");
    await page.locator(tid("palette-frame_position")).click();
    const form = page.locator(tid("new-task"));
    await form.waitFor();
    const frame = form.locator(tid("param-frame"));
    assert.equal(await frame.evaluate((el) => el.tagName), "SELECT", "the frame is a list");
    const offered = await frame.locator("option").allTextContents();
    for (const f of frames) assert.ok(offered.includes(f.name), `${f.name} offered`);
    const check = async (name) => {
      const pose = frames.find((f) => f.name === name).position;
      await waitFor(`the target at ${name}`, async () => {
        for (let i = 0; i < 3; i++) if (Math.abs(Number(await form.locator(tid(`param-target-${i}`)).inputValue()) - pose[i]) > 1e-3) return false;
        return true;
      }, 5000);
    };
    const first = await frame.inputValue();
    await check(first);
    const at = (n) => frames.find((f) => f.name === n).position;
    const far = (n) => Math.max(...at(n).map((v, i) => Math.abs(v - at(first)[i]))) > 0.05;
    const other = frames.map((f) => f.name).find((n) => n !== first && far(n));
    assert.ok(other, "another frame elsewhere");
    await frame.selectOption(other);
    await check(other);
    await shot(page, "explain-frames");
    await page.locator(tid("close-editor")).click();
    await srv.send("POST", "/api/sim/resume");
  });

  it("redo puts an undone edit back (the button)", async () => {
    const before = await gamma(1);
    await page.locator(tid("gamma-1")).fill("321");
    await page.locator(tid("gamma-1")).press("Enter");
    await waitFor("γ 321", async () => (await gamma(1)) === 321);
    assert.equal(await page.locator(tid("redo")).isDisabled(), true, "nothing to redo yet");
    await page.locator(tid("undo")).click();
    await waitFor("γ back", async () => (await gamma(1)) === before);
    await waitFor("redo offered", async () => !(await page.locator(tid("redo")).isDisabled()));
    assert.match(await page.locator(tid("redo")).getAttribute("title"), /γ of/);
    await page.locator(tid("redo")).click();
    await waitFor("γ 321 again", async () => (await gamma(1)) === 321);
    await waitFor("nothing left to redo", async () => await page.locator(tid("redo")).isDisabled());
  });

  it("keyboard: Space pauses and resumes, S steps, Ctrl+Z / Ctrl+Shift+Z undo and redo, R resets, C frames the camera — not while typing", async () => {
    await page.evaluate(() => document.activeElement instanceof HTMLElement && document.activeElement.blur());
    const paused0 = (await health()).paused;
    await page.keyboard.press("Space");
    await waitFor("Space toggles pause", async () => (await health()).paused === !paused0);
    if (!(await health()).paused) {
      await page.keyboard.press("Space");
      await waitFor("paused", async () => (await health()).paused);
    }
    const step0 = (await health()).step;
    await page.keyboard.press("s");
    await waitFor("S steps once", async () => (await health()).step === step0 + 1);
    // typed into a field, the same key is the field's
    await page.locator(tid("gamma-1")).focus();
    await page.keyboard.press("s");
    await sleep(400);
    assert.equal((await health()).step, step0 + 1, "S typed into γ does not step");
    await page.evaluate(() => document.activeElement instanceof HTMLElement && document.activeElement.blur());
    // undo / redo (γ is 321 from the redo test)
    const g = await gamma(1);
    await page.locator(tid("gamma-1")).fill("654");
    await page.locator(tid("gamma-1")).press("Enter");
    await waitFor("γ 654", async () => (await gamma(1)) === 654);
    await page.evaluate(() => document.activeElement instanceof HTMLElement && document.activeElement.blur());
    await page.keyboard.press("Control+z");
    await waitFor("Ctrl+Z undoes", async () => (await gamma(1)) === g);
    await page.keyboard.press("Control+Shift+z");
    await waitFor("Ctrl+Shift+Z redoes", async () => (await gamma(1)) === 654);
    // R resets: the time starts again
    await srv.send("POST", "/api/sim/resume");
    await waitFor("time running", async () => (await health()).t > 0.5, 8000);
    await page.keyboard.press("r");
    await waitFor("R resets", async () => (await health()).t < 0.4, 5000);
    // C asks the server to frame the camera again (this page hides the 3D scene: a stand-in
    // frame makes the page act as if it were shown)
    await page.evaluate(() => document.getElementById("scene").append(document.createElement("iframe")));
    const asked = page.waitForRequest((r) => r.url().endsWith("/api/scene/reset-camera") && r.method() === "POST", { timeout: 5000 });
    await page.keyboard.press("c");
    await asked;
    await page.evaluate(() => document.querySelector("#scene iframe")?.remove());
    // Space resumes again
    const p = (await health()).paused;
    await page.keyboard.press(" ");
    await waitFor("Space again", async () => (await health()).paused === !p);
    if ((await health()).paused) await srv.send("POST", "/api/sim/resume");
  });
});
