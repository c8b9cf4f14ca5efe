// End-to-end, share and replay against a real `taskstack serve`: a Share link opened in another
// browser brings back the same experiment (stack, solver, ghost, start state), in the URL and
// through the server's store; a recorded run downloads as one file that Replay plays with a
// scrubber and whose figures `taskstack replay` computes the same.
import assert from "node:assert/strict";
import { spawnSync } from "node:child_process";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";
import { gunzipSync } from "node:zlib";
import { launch } from "./browser.mjs";
import { ARTIFACTS, client, open, shot, sleep, tid, waitFor } from "./helpers.mjs";
import { REPO, startServer } from "./server.mjs";

let server, browser, page, srv;
const errors = [];

/** What a shared experiment must bring back: the stack in force, the ghost, the start state. */
async function experimentState() {
  const [stack, ghost, exp] = await Promise.all([srv.stack(), srv.get("/api/ghost"), srv.get("/api/experiment")]);
  return { document: stack.document, ghost, start: exp.initial_state, model: exp.model };
}

/** Open `link` in a browser of its own (a new profile: nothing shared with the first page). */
async function openElsewhere(link) {
  const other = await launch();
  try {
    const p = await other.ctx.newPage();
    const errs = [];
    p.on("pageerror", (e) => errs.push(e.message));
    await p.goto(link);
    await p.locator(tid("level-1")).waitFor({ timeout: 15000 });
    return { other, p, errs };
  } catch (err) {
    await other.close();
    throw err;
  }
}

describe("share and replay", { timeout: 240000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer({ preset: "dual_arm_assembly" }), launch()]);
    srv = client(server);
    console.log(`# server: ${server.command}`);
    page = await open(browser, server, { errors });
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  for (const how of ["url", "store"]) {
    it(`a Share link (${how}) opens the same experiment in a new browser`, async () => {
      await srv.preset("dual_arm_assembly");
      const r = await srv.send("PATCH", "/api/stack/levels/2", { gamma: how === "url" ? 42 : 43 });
      assert.equal(r.status, 200, JSON.stringify(r.body));
      assert.equal((await srv.send("PUT", "/api/ghost", { method: "slp" })).status, 200);
      await waitFor("the page shows the edit", async () => (await page.locator(tid("gamma-2")).inputValue()) === String(how === "url" ? 42 : 43), 10000);
      const want = await experimentState();
      if (how === "store") await page.locator(tid("share")).evaluate((b) => (b.dataset.urlLimit = "100"));
      await page.locator(tid("share")).click();
      const pattern = how === "url" ? /#x=[\w-]+$/ : /#s=[0-9a-f]{16}$/;
      const link = await waitFor(`a link (${pattern})`, async () => {
        const v = await page.locator(tid("share-link")).inputValue();
        return pattern.test(v) && v;
      });
      assert.ok(how === "store" || link.length <= 2000, `a URL link of ${link.length} chars`);
      await shot(page, `share-${how}`);
      await page.locator(tid("share-close")).click();
      await page.locator(tid("share")).evaluate((b) => delete b.dataset.urlLimit);

      await srv.preset("didactical"); // the server has moved on meanwhile
      const { other, p, errs } = await openElsewhere(link);
      try {
        await waitFor("the shared stack in force", async () => {
          if (JSON.stringify((await srv.stack()).document) === JSON.stringify(want.document)) return true;
          const banner = p.locator(tid("error"));
          if (await banner.isVisible()) assert.fail(`the page refused the link: ${await banner.innerText()}`);
          return false;
        }, 20000);
        const got = await experimentState();
        assert.deepEqual(got, want);
        const h = await srv.health();
        assert.ok(h.t < 5, `restarted from the start state (t = ${h.t})`);
        await waitFor("the new page shows the shared stack", async () =>
          (await p.locator(tid("level-1")).getAttribute("data-name")) === want.document.levels[1].name, 10000);
        assert.equal(new URL(p.url()).hash, "", "the fragment is dropped once opened (a reload keeps the session)");
        assert.deepEqual(errs, []);
      } finally {
        await other.close();
      }
    });
  }

  it("a shared id the server does not keep says so", async () => {
    const { other, p } = await openElsewhere(`${server.url}/?scene=0#s=0123456789abcdef`);
    try {
      await waitFor("the error banner", async () => /no shared experiment/.test(await p.locator(tid("error")).innerText()), 10000);
    } finally {
      await other.close();
    }
  });

  it("records a run, downloads it, replays it with the same figures", async () => {
    await srv.preset("dual_arm_assembly");
    await srv.send("DELETE", "/api/ghost");
    await page.locator(tid("record")).click();
    await waitFor("recording", async () => (await page.locator(tid("record")).getAttribute("data-state")) === "recording");
    await sleep(2500);
    await page.locator(tid("record")).click();
    const shown = await waitFor("the recorded figures", async () => {
      if (await page.locator(tid("record-result")).isHidden()) return "";
      return page.locator(tid("record-figures")).innerText();
    }, 10000);
    const [download] = await Promise.all([page.waitForEvent("download"), page.locator(tid("record-download")).click()]);
    assert.match(download.suggestedFilename(), /^taskstack-dual_arm_assembly-.*\.json\.gz$/);
    const path = join(ARTIFACTS, "recording.json.gz");
    await download.saveAs(path);
    const file = JSON.parse(gunzipSync(readFileSync(path)).toString("utf8"));
    assert.equal(file.format, "taskstack-recording");
    const steps = file.records.map((r) => r.step);
    assert.ok(steps.length > 200, `${steps.length} steps in ~2.5 s`);
    assert.deepEqual(steps, steps.map((_, i) => steps[0] + i), "every step, none missed");
    assert.match(shown, new RegExp(`^${file.metrics.steps} steps · ${file.metrics.duration_s.toFixed(3)} s · `));

    // headless: `taskstack replay` computes the figures the server reported when it stopped
    const cli = spawnSync(join(REPO, ".venv", "bin", "taskstack"), ["replay", path, "--metrics", "-"], { encoding: "utf8" });
    assert.equal(cli.status, 0, cli.stderr);
    assert.deepEqual(JSON.parse(cli.stdout), file.metrics);

    // in the page: the same figures, the plots fed from the recording, a scrubber
    const [chooser] = await Promise.all([page.waitForEvent("filechooser"), page.locator(tid("replay")).click()]);
    await chooser.setFiles(path);
    await page.locator(tid("replay-bar")).waitFor({ state: "visible", timeout: 10000 });
    assert.equal(await page.locator(tid("replay-figures")).innerText(), shown);
    const lastT = () => page.locator(tid("plot-violations")).getAttribute("data-last-t").then(Number);
    const tEnd = file.records[file.records.length - 1].t;
    await waitFor("the plots at the recording's end", async () => Math.abs((await lastT()) - tEnd) < 1e-3, 5000);
    await sleep(500); // the live stream goes on: the plots stay on the recording
    assert.ok(Math.abs((await lastT()) - tEnd) < 1e-3, "the live stream is held off the replayed plots");
    const k = Math.floor(file.records.length / 3);
    await page.locator(tid("replay-scrubber")).evaluate((el, v) => {
      el.value = String(v);
      el.dispatchEvent(new Event("input"));
    }, k);
    await waitFor("the plots at the scrubbed time", async () => Math.abs((await lastT()) - file.records[k].t) < 1e-3, 5000);
    assert.match(await page.locator(tid("replay-time")).innerText(), new RegExp(`t = ${file.records[k].t.toFixed(2)} s`));
    // the 3D robot takes the scrubbed step's pose (the live one goes on)
    const posedAt = (rec) => async () => {
      const pose = await srv.get("/api/recording/pose");
      const drawn = Object.fromEntries(pose.joints.map((j, i) => [j, pose.q[i]]));
      return pose.replaying && file.joints.every((j, i) => Math.abs(drawn[j] - rec.q[i]) < 1e-9);
    };
    await waitFor("the 3D robot at the scrubbed pose", posedAt(file.records[k]), 5000);
    await shot(page, "replay");
    await page.locator(tid("replay-close")).click();
    await waitFor("the live plots again", async () => (await lastT()) > tEnd, 10000);
    await waitFor("the 3D robot live again", async () => !(await srv.get("/api/recording/pose")).replaying, 5000);
    assert.deepEqual(errors, []);
  });
});
