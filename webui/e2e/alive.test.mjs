// End-to-end, the playground comes alive, against a real `taskstack serve`: the
// timeline segment, the ghost robot, stacks built in the page (palette, parameters, levels,
// undo), export/import, infeasibility explained, a target moving the arm. A screenshot of each
// state goes to e2e/artifacts/.
import assert from "node:assert/strict";
import { readFile } from "node:fs/promises";
import { after, before, describe, it } from "node:test";
import { launch } from "./browser.mjs";
import { canonical, client, levels, open, plotsMoving, shot, sleep, tid, waitFor } from "./helpers.mjs";
import { startServer } from "./server.mjs";

let server, browser, page, srv;
const errors = [];

const ghostOf = async () => srv.get("/api/ghost");
const lastRecord = async (robot = "main") => (await srv.get(`/api/telemetry?last=1&robot=${robot}`)).records[0];
const legend = (id) => page.locator(`${tid(id)} .legend`).innerText();

describe("the playground comes alive", { timeout: 240000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer({ preset: "didactical" }), launch()]);
    srv = client(server);
    console.log(`# server: ${server.command}`);
    page = await open(browser, server, { errors });
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  it("shows which timeline segment is in force (didactical), until the stack is edited", async () => {
    await srv.send("POST", "/api/sim/reset");
    const seg = page.locator(tid("segment"));
    await waitFor("segment 1", async () => (await seg.getAttribute("data-segment")) === "1", 10000);
    await waitFor("segment 1's order", async () => /segment 1 .*S2 ≻ S1 ≻ S3/.test(await seg.innerText()));
    assert.equal(await page.locator(tid("level-1")).getAttribute("data-name"), "S2");
    await shot(page, "segment-1");
    await waitFor("segment 2", async () => (await seg.getAttribute("data-segment")) === "2", 10000);
    await waitFor("segment 2's order", async () => /segment 2 .*S1_S2_tie ≻ S3/.test(await seg.innerText()));
    // an edit leaves the timeline: the page says so
    await page.locator(tid("gamma-1")).fill("500");
    await page.locator(tid("gamma-1")).press("Enter");
    await waitFor("timeline off", async () => /timeline off/.test(await seg.innerText()));
    assert.equal((await srv.stack()).timeline, false);
  });

  it("switches the ghost on, changes its method, syncs it and switches it off", async () => {
    await srv.preset("dual_arm_assembly");
    await waitFor("the dual-arm stack", async () => (await page.locator(tid("level-1")).getAttribute("data-name")) === (await srv.stack()).document.levels[1].name, 10000);
    const a = await srv.solver();
    await page.locator(tid("ghost-toggle")).check();
    const g = await waitFor("the ghost on", async () => { const s = await ghostOf(); return s.on && s; });
    assert.notEqual(g.method, a.method, "B starts with another method than A");
    assert.equal(g.regularization, a.regularization);
    await waitFor("B in the joints plot", async () => (await page.locator(tid("plot-sparsity")).getAttribute("data-last-b")) !== "", 10000);
    for (const id of ["plot-violations", "plot-sparsity", "plot-solve-time"])
      await waitFor(`${id}: a legend naming A and B`, async () => {
        const text = await legend(id);
        return text.includes(`A ${a.method}·${a.regularization}`) && text.includes(`B ${g.method}·${g.regularization}`);
      });
    assert.equal(await page.locator(tid("plot-sparsity")).getAttribute("data-series"), "3", "A, B and the optimum");
    await sleep(3000); // for the picture only: a few seconds of A and B in the plots
    await shot(page, "ghost-on");

    await page.locator(tid("ghost-method")).selectOption("dt");
    await waitFor("B runs dt", async () => (await ghostOf()).method === "dt");
    await waitFor("the stream's ghost runs dt", async () => (await fetchStreamGhost())?.method === "dt");
    await waitFor("the legend says B dt", async () => (await legend("plot-solve-time")).includes("B dt·"));
    await page.locator(tid("ghost-gamma")).fill("300");
    await page.locator(tid("ghost-gamma")).press("Enter");
    await waitFor("B's γ", async () => (await ghostOf()).gamma === 300);

    const sync = page.waitForResponse((r) => r.url().endsWith("/api/ghost/sync"));
    await page.locator(tid("ghost-sync")).click();
    assert.equal((await sync).status(), 200);

    await page.locator(tid("ghost-toggle")).uncheck();
    await waitFor("the ghost off", async () => !(await ghostOf()).on);
    await waitFor("the stream without a ghost", async () => (await fetchStreamGhost()) === undefined);
    await waitFor("the legend: B off", async () => !(await legend("plot-solve-time")).includes("B dt"));
    assert.equal(await page.locator(tid("ghost-sync")).isDisabled(), true);
  });

  it("adds a task from the palette, changes a parameter, removes it, and undoes all of it", async () => {
    const s0 = await srv.stack();
    const palette = page.locator(tid("task-palette"));
    const types = (await srv.get("/api/task-types")).map((t) => t.type);
    for (const t of types) assert.equal(await palette.locator(tid(`palette-${t}`)).count(), 1, `palette-${t}`);

    await page.locator(tid("palette-frame_position")).click();
    const form = page.locator(tid("new-task"));
    await form.waitFor();
    await form.locator(tid("new-task-name")).fill("probe");
    const frames = s0.document.levels.flatMap((l) => l.tasks).flatMap((t) => Object.entries(t).filter(([k]) => k.startsWith("frame")).map(([, v]) => v));
    assert.ok(frames.includes(await form.locator(tid("param-frame")).inputValue()), "a frame the stack uses");
    const last = s0.document.levels.length - 1;
    assert.equal(await form.locator(tid("new-task-level")).inputValue(), String(last), "the lowest level by default");
    for (const [i, v] of ["0.45", "-0.1", "0.35"].entries()) await form.locator(tid(`param-target-${i}`)).fill(v);
    await form.locator(tid("add-task")).click();
    const s1 = await waitFor("probe in GET /api/stack", async () => { const s = await srv.stack(); return levels(s)[last].includes("probe") && s; });
    const probe = s1.document.levels[last].tasks.find((t) => t.name === "probe");
    assert.deepEqual(probe.target, [0.45, -0.1, 0.35]);
    assert.equal(probe.gain, 1);
    const params = page.locator(tid("task-params-probe"));
    await params.waitFor();
    assert.ok(await page.locator(`${tid(`level-${last}`)} ${tid("task-probe")}`).isVisible());
    await shot(page, "task-added");

    await params.locator(tid("param-probe-gain")).fill("3");
    await params.locator(tid("apply-params-probe")).click();
    await waitFor("gain 3", async () => (await srv.stack()).document.levels[last].tasks.find((t) => t.name === "probe")?.gain === 3);
    await waitFor("the form shows gain 3", async () => (await page.locator(tid("param-probe-gain")).inputValue()) === "3");

    // a level: added, renamed, removed
    await page.locator(tid("add-level")).click();
    const n = s1.document.levels.length;
    await waitFor("a new empty level", async () => (await srv.stack()).document.levels.length === n + 1);
    await page.locator(tid(`rename-level-${n}`)).click();
    await page.locator(tid(`level-name-${n}`)).fill("scratch");
    await page.locator(tid(`level-name-${n}`)).press("Enter");
    await waitFor("renamed", async () => (await srv.stack()).document.levels[n]?.name === "scratch");
    await page.locator(tid(`remove-level-${n}`)).click();
    await waitFor("the level removed", async () => (await srv.stack()).document.levels.length === n);

    await page.locator(tid("remove-task-probe")).click();
    await waitFor("probe removed", async () => !levels(await srv.stack()).flat().includes("probe"));
    // the page hears of the new stack a moment after the API (its next telemetry batch)
    await waitFor("the page drops probe", async () => (await page.locator(tid("task-probe")).count()) === 0);

    // undo, edit by edit: remove level, rename, add level, remove task, gain, add task
    const undo = page.locator(tid("undo"));
    const steps = [
      (s) => levels(s).flat().includes("probe"), // the removal undone
      (s) => s.document.levels.length === n + 1, // the level back
      (s) => s.document.levels[n].name !== "scratch", // its old name
      (s) => s.document.levels.length === n, // no new level
      (s) => s.document.levels[last].tasks.find((t) => t.name === "probe")?.gain === 1,
      (s) => !levels(s).flat().includes("probe"),
    ];
    for (const [i, ok] of steps.entries()) {
      const v = (await srv.stack()).version;
      await undo.click();
      await waitFor(`undo ${i + 1}`, async () => { const s = await srv.stack(); return s.version > v && ok(s); });
    }
    assert.equal(canonical((await srv.stack()).document), canonical(s0.document), "back to the stack we started from");
    await waitFor("nothing more to undo", async () => undo.isDisabled());
  });

  it("exports the stack as JSON and YAML, and importing it gives the same GET /api/stack", async () => {
    const s0 = await srv.stack();
    for (const format of ["json", "yaml"]) {
      await page.locator(tid("export-stack")).click();
      await page.locator(tid(`export-${format}`)).check();
      const text = await page.locator(tid("export-text")).inputValue();
      if (format === "json") assert.equal(canonical(JSON.parse(text)), canonical(s0.document));
      else assert.match(text, /^levels:/m);
      if (format === "yaml") {
        await shot(page, "export-yaml");
        const download = page.waitForEvent("download");
        await page.locator(tid("export-download")).click();
        const file = await download;
        assert.match(file.suggestedFilename(), /\.yaml$/);
        assert.equal(await readFile(await file.path(), "utf8"), text, "the download is what the dialog shows");
      }
      await page.locator(tid("export-close")).click();

      // change the stack, then import what was exported
      const [first] = levels(s0)[1];
      const r = await srv.send("PATCH", `/api/stack/tasks/${first}`, { enabled: false });
      assert.equal(r.status, 200);
      await waitFor("the page sees the change", async () => !(await page.locator(tid(`enable-${first}`)).isChecked()));
      await page.locator(tid("import-stack")).click();
      if (format === "json") await page.locator(tid("import-text")).fill(text); // pasted
      else {
        await page.locator(tid("import-text")).fill("");
        await page.locator(tid("import-file")).setInputFiles({ name: "stack.yaml", mimeType: "application/yaml", buffer: Buffer.from(text) });
        await waitFor("the file read into the dialog", async () => (await page.locator(tid("import-text")).inputValue()) === text);
      }
      await page.locator(tid("import-apply")).click();
      await waitFor(`the ${format} import in force`, async () => canonical((await srv.stack()).document) === canonical(s0.document));
      await page.locator(tid("import-dialog")).waitFor({ state: "hidden" });
      await waitFor("the page shows it", async () => page.locator(tid(`enable-${first}`)).isChecked());
    }
    // something that is not a stack is refused in the dialog, nothing sent
    const v = (await srv.stack()).version;
    await page.locator(tid("import-stack")).click();
    await page.locator(tid("import-text")).fill("just: text");
    await page.locator(tid("import-apply")).click();
    assert.match(await page.locator(tid("import-error")).innerText(), /no stack in it/);
    await page.locator(tid("import-close")).click();
    assert.equal((await srv.stack()).version, v);
  });

  it("explains a refused edit: the hard rows that conflict, their tasks marked, the stack kept", async () => {
    const s0 = await srv.stack();
    const limit0 = s0.document.levels[0].tasks.find((t) => t.name === "velocity_limits").limit;
    await page.locator(tid("task-velocity_limits")).click();
    const params = page.locator(tid("task-params-velocity_limits"));
    await params.waitFor();
    const box = page.locator(tid("infeasible-rows"));
    // a velocity limit of 0 is infeasible only while the arms move (the preset cycles: they
    // stop for a moment when they turn back); an edit made while at rest is taken back
    for (let attempt = 1; ; attempt++) {
      await waitFor("the arms moving", async () => Math.max(...(await lastRecord()).qdot_meas.map(Math.abs)) > 0.2, 15000, 50);
      await params.locator(tid("param-velocity_limits-limit")).fill("0");
      await params.locator(tid("apply-params-velocity_limits")).click();
      const refused = await waitFor("the reply", async () => (await box.isVisible()) ? "refused" :
        (await srv.stack()).document.levels[0].tasks.find((t) => t.name === "velocity_limits").limit === 0 ? "taken" : false);
      if (refused === "refused") break;
      assert.ok(attempt < 3, "a zero velocity limit was taken three times: the arms were never moving?");
      await page.locator(tid("undo")).click();
      await waitFor("limit back", async () => (await srv.stack()).document.levels[0].tasks.find((t) => t.name === "velocity_limits").limit === limit0);
    }
    const text = await box.innerText();
    assert.match(text, /infeasible/);
    // each row named by its joint (the robot's names, from the telemetry)
    assert.match(text, /velocity_limits rows? \d+ \((turntable|(left|right)_joint[1-7])\)/);
    assert.match(await page.locator(tid("task-velocity_limits")).getAttribute("class"), /\bconflict\b/);
    assert.match(await page.locator(tid("error")).innerText(), /422.*infeasible/);
    const kept = await srv.stack();
    assert.equal(kept.document.levels[0].tasks.find((t) => t.name === "velocity_limits").limit, limit0);
    await waitFor("the form shows the limit in force", async () =>
      Number(await page.locator(tid("param-velocity_limits-limit")).inputValue()) === limit0);
    await shot(page, "infeasible");
    // the next accepted edit clears it
    await page.locator(tid("gamma-1")).fill("200");
    await page.locator(tid("gamma-1")).press("Enter");
    await box.waitFor({ state: "hidden" });
    assert.doesNotMatch(await page.locator(tid("task-velocity_limits")).getAttribute("class"), /\bconflict\b/);
  });

  it("a target moved through the API moves the arm; the page shows the target", async () => {
    await srv.preset("interactive");
    await waitFor("the interactive stack", async () => (await page.locator(tid("task-left_reach")).count()) === 1, 10000);
    await sleep(1500); // at rest: the targets start where the tools are
    const r0 = await lastRecord();
    const left = (await srv.stack()).document.levels.flatMap((l) => l.tasks).find((t) => t.name === "left_reach");
    const target = [left.target[0] + 0.1, left.target[1] + 0.1, left.target[2] - 0.05];
    const r = await srv.send("PUT", "/api/targets/left_reach", { target });
    assert.equal(r.status, 200, JSON.stringify(r.body));
    const moved = await waitFor("the arm moving", async () => {
      const q = (await lastRecord()).q;
      const d = Math.max(...q.map((v, i) => Math.abs(v - r0.q[i])));
      return d > 0.02 && d;
    }, 10000);
    console.log(`# largest joint change after the target move: ${moved.toFixed(3)} rad`);
    await page.locator(tid("task-left_reach")).click();
    await waitFor("the form shows the new target", async () =>
      Number(await page.locator(tid("param-left_reach-target-0")).inputValue()) === target[0]);
    await waitFor("the joint-activity strip shows motion", async () =>
      Number(await page.locator(tid("plot-joint-activity")).getAttribute("data-moving")) > 0);
    const labels = (await page.locator(tid("plot-joint-activity")).getAttribute("data-labels")).split(" ");
    assert.equal(labels.length, 15);
    assert.deepEqual([labels[0], labels[1], labels[14]], ["turntable", "left_joint1", "right_joint7"]);
    // and from the page: only the target changed → PUT /api/targets/left_reach
    const put = page.waitForRequest((q) => q.method() === "PUT" && q.url().endsWith("/api/targets/left_reach"));
    await page.locator(tid("param-left_reach-target-2")).fill(String(target[2] + 0.05));
    await page.locator(tid("apply-params-left_reach")).click();
    await put;
    await waitFor("the target in GET /api/stack", async () =>
      (await srv.stack()).document.levels.flatMap((l) => l.tasks).find((t) => t.name === "left_reach").target[2] === target[2] + 0.05);
    await plotsMoving(page);
    await shot(page, "interactive-target");
    assert.deepEqual(errors, [], "no uncaught page errors");
  });
});

/** The ghost part of the next telemetry message (undefined: the ghost is off). */
async function fetchStreamGhost() {
  return page.evaluate(() => new Promise((ok, fail) => {
    const ws = new WebSocket(`ws://${location.host}/ws/telemetry`);
    ws.onmessage = (e) => { ok(JSON.parse(e.data).ghost); ws.close(); };
    ws.onerror = () => fail(new Error("ws"));
  }));
}
