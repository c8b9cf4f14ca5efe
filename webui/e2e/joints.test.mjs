// End-to-end, the joint sliders of the paused robot against a real `taskstack serve`: shown
// only while paused, one per joint within its range; moving one puts the robot there (GET
// /api/sim/joints) and a resume runs on from that pose (the first record after it starts
// there). Screenshot in e2e/artifacts/.
import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";
import { launch } from "./browser.mjs";
import { client, open, shot, tid, waitFor } from "./helpers.mjs";
import { startServer } from "./server.mjs";

let server, browser, page, srv;
const errors = [];
const JOINT = "elbow_joint";
const MOVE = 0.3; // [rad]

describe("joint sliders for the paused robot", { timeout: 180000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer({ preset: "interactive_ur5" }), launch()]);
    srv = client(server);
    console.log(`# server: ${server.command}`);
    page = await open(browser, server, { errors, width: 1440, height: 900 });
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
    assert.deepEqual(errors, [], "no page errors");
  });

  it("hidden while running, one slider per joint within its range once paused", async () => {
    assert.equal(await page.locator(tid("joint-sliders")).isVisible(), false);
    await page.locator(tid("sim-pause")).click();
    await waitFor("the sliders", () => page.locator(tid("joint-sliders")).isVisible());
    const joints = await srv.get("/api/sim/joints");
    assert.equal(joints.paused, true);
    const sliders = await page.locator(`${tid("joint-sliders")} input[type=range]`).evaluateAll((els) =>
      els.map((e) => ({ joint: e.dataset.joint, min: Number(e.min), max: Number(e.max), value: Number(e.value) })));
    assert.deepEqual(sliders.map((s) => s.joint), joints.joints);
    sliders.forEach((s, k) => {
      assert.equal(s.min, joints.lower[k] ?? -Math.PI);
      assert.equal(s.max, joints.upper[k] ?? Math.PI);
      assert.ok(Math.abs(s.value - joints.q[k]) < 1e-3, `${s.joint}: slider ${s.value}, q ${joints.q[k]}`);
    });
    await shot(page, "joint-sliders-paused");
  });

  it("a slider moved sets the robot's q, and a resume runs on from it", async () => {
    const before = await srv.get("/api/sim/joints");
    const k = before.joints.indexOf(JOINT);
    // the slider snaps to its step grid: the value it took is the one sent
    const target = await page.locator(tid(`joint-slider-${JOINT}`)).evaluate((el, v) => {
      el.value = String(v);
      el.dispatchEvent(new Event("input", { bubbles: true }));
      el.dispatchEvent(new Event("change", { bubbles: true }));
      return Number(el.value);
    }, before.q[k] + MOVE);
    assert.ok(Math.abs(target - before.q[k] - MOVE) < 1e-3);
    await waitFor("q set", async () => Math.abs((await srv.get("/api/sim/joints")).q[k] - target) < 1e-9);
    const set = await srv.get("/api/sim/joints");
    set.q.forEach((v, i) => i !== k && assert.ok(Math.abs(v - before.q[i]) < 1e-9, `${set.joints[i]} moved`));
    const paused = await srv.health();
    await page.locator(tid("sim-pause")).click(); // resume
    await waitFor("hidden again", async () => !(await page.locator(tid("joint-sliders")).isVisible()));
    await waitFor("running on", async () => (await srv.health()).t > paused.t + 0.3);
    const { records } = await srv.get("/api/telemetry?last=2000");
    const first = records.find((r) => r.step === paused.step);
    assert.ok(first, `no record of step ${paused.step}`);
    first.q.forEach((v, i) => assert.ok(Math.abs(v - set.q[i]) < 1e-9, `step ${first.step} ${set.joints[i]}: ${v} vs ${set.q[i]}`));
    const r = await srv.send("PUT", "/api/sim/joints", { q: set.q });
    assert.equal(r.status, 409, "refused while running");
  });
});
