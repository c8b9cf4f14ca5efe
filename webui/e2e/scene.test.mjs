// End-to-end: the 3D scene. Every preset frames its robot (it spans ≥ 50 % of the scene's
// height at 1280×720 and 1440×900), reset-camera after an orbit frames it again, and five drags
// of an `interactive` gizmo move its target without turning the camera. Measured from the
// camera each browser tab reports to Viser (its frustum: position, look-at, up, fov, canvas
// size) and the robot's bounding-box corners from GET /api/scene, projected here.
import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";
import { launch } from "./browser.mjs";
import { client, open, shot, sleep, tid, waitFor } from "./helpers.mjs";
import { startServer } from "./server.mjs";

const PRESETS = ["dual_arm_assembly", "didactical", "interactive", "interactive_ur5", "interactive_panda"];
const SIZES = [[1280, 720], [1440, 900]];
const MIN_SHARE = 0.5; // of the scene's height the robot spans

let server, browser, srv;
const errors = [];

const sub = (a, b) => a.map((v, i) => v - b[i]);
const dot = (a, b) => a.reduce((s, v, i) => s + v * b[i], 0);
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a) => a.map((v) => v / Math.hypot(...a));

/** World point → canvas pixels of a reported camera (a pinhole with its vertical fov). */
export function project(cam, p) {
  const f = unit(sub(cam.look_at, cam.position));
  const r = unit(cross(f, cam.up));
  const u = cross(r, f);
  const rel = sub(p, cam.position);
  const depth = dot(rel, f);
  const t = Math.tan(cam.fov / 2);
  const aspect = cam.width / cam.height;
  return {
    x: ((dot(rel, r) / (depth * t * aspect) + 1) / 2) * cam.width,
    y: ((1 - dot(rel, u) / (depth * t)) / 2) * cam.height,
    depth,
  };
}

/** Share of the canvas height the points span (the parts inside the view). */
function heightShare(cam, points) {
  const ys = points.map((p) => Math.min(cam.height, Math.max(0, project(cam, p).y)));
  return (Math.max(...ys) - Math.min(...ys)) / cam.height;
}

/** The newest tab's camera (each test's page is the last one opened). */
async function view() {
  const s = await srv.get("/api/scene");
  const cam = s.cameras.reduce((a, c) => (!a || c.client_id > a.client_id ? c : a), null);
  return { ...s, cam };
}

/** Wait until the newest tab's camera frames the robot; its view and share. */
async function framed(what) {
  let last = 0;
  const v = await waitFor(`${what}: the robot spans ≥ ${MIN_SHARE} of the scene (last ${last.toFixed(2)})`, async () => {
    const v = await view();
    if (!v.cam || v.robot.length === 0) return false;
    last = heightShare(v.cam, v.robot);
    return last >= MIN_SHARE ? v : false;
  }, 30000, 250);
  return { ...v, share: heightShare(v.cam, v.robot) };
}

/** Real mouse input through CDP (reaches into the Viser iframe), `steps` moves in between. */
async function mouseDrag(page, [x0, y0], [x1, y1], steps = 10) {
  const cdp = await page.context().newCDPSession(page);
  const send = (type, x, y, extra = {}) => cdp.send("Input.dispatchMouseEvent", { type, x, y, button: "left", ...extra });
  await send("mouseMoved", x0, y0, { button: "none" });
  await sleep(150);
  await send("mousePressed", x0, y0, { buttons: 1, clickCount: 1 });
  for (let i = 1; i <= steps; i++) {
    await send("mouseMoved", x0 + ((x1 - x0) * i) / steps, y0 + ((y1 - y0) * i) / steps, { buttons: 1 });
    await sleep(40);
  }
  await send("mouseReleased", x1, y1, { buttons: 0, clickCount: 1 });
  await cdp.detach();
}

const moved = (a, b, tol) => Math.hypot(...sub(a, b)) > tol;

async function sceneBox(page) {
  const b = await page.locator(`${tid("scene")} iframe`).boundingBox();
  assert.ok(b, "the scene's iframe is shown");
  return b;
}

describe("the 3D scene: framing, reset-camera, gizmo drags", { timeout: 420000 }, () => {
  before(async () => {
    [server, browser] = await Promise.all([startServer(), launch()]);
    srv = client(server);
    console.log(`# server: ${server.command}`);
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  for (const [width, height] of SIZES)
    it(`${width}×${height}: every preset's robot spans ≥ half the scene's height`, async () => {
      await srv.preset(PRESETS[0]);
      const page = await open(browser, server, { scene: true, errors, width, height });
      try {
        for (const name of PRESETS) {
          const before = (await srv.get("/api/scene")).framings;
          if (name !== PRESETS[0]) await srv.preset(name);
          if (name !== PRESETS[0]) await waitFor(`${name} framed`, async () => (await srv.get("/api/scene")).framings > before, 20000);
          const v = await framed(`${name} at ${width}×${height}`);
          // (a vertical fov: the share of the height does not depend on the canvas's size,
          // which Viser reports only with a camera move)
          const box = await sceneBox(page);
          console.log(`# ${name} ${width}×${height}: robot spans ${(100 * v.share).toFixed(0)} % of the scene's ${Math.round(box.height)} px`);
          await sleep(1500); // drawn
          await shot(page, `scene-${name}-${width}x${height}`);
        }
      } finally {
        await page.close();
      }
    });

  it("reset-camera after an orbit frames the robot again", async () => {
    await srv.preset("interactive");
    const page = await open(browser, server, { scene: true, errors, width: 1280, height: 720 });
    try {
      const box = await sceneBox(page);
      const first = await framed("interactive on load");
      // orbit: a drag on the floor, left of the robot
      await mouseDrag(page, [box.x + 60, box.y + box.height - 30], [box.x + 300, box.y + box.height - 90]);
      const orbited = await waitFor("the camera orbited", async () => {
        const v = await view();
        return moved(v.cam.position, first.cam.position, 0.1) ? v : false;
      }, 10000);
      assert.ok(heightShare(orbited.cam, orbited.robot) < first.share - 0.02 || moved(orbited.cam.position, first.cam.position, 0.1));
      await page.locator(tid("reset-camera")).click();
      const back = await waitFor("the camera framed again", async () => {
        const v = await view();
        return !moved(v.cam.position, first.cam.position, 0.05) ? v : false;
      }, 15000);
      assert.ok(heightShare(back.cam, back.robot) >= MIN_SHARE, "the robot spans ≥ half the height again");
      // the same with the C key (the page focused: keys pressed in the scene go to Viser)
      await mouseDrag(page, [box.x + 60, box.y + box.height - 30], [box.x + 300, box.y + box.height - 90]);
      await waitFor("the camera orbited again", async () => moved((await view()).cam.position, first.cam.position, 0.1), 10000);
      await page.locator("header.bar h1").click();
      await page.keyboard.press("c");
      await waitFor("the C key framed it again", async () => !moved((await view()).cam.position, first.cam.position, 0.05), 15000);
    } finally {
      await page.close();
    }
  });

  it("five drags of a target's gizmo move the target, none turns the camera", async () => {
    await srv.preset("interactive");
    const page = await open(browser, server, { scene: true, errors, width: 1440, height: 900 });
    const target = async (task) => {
      const s = await srv.stack();
      const t = s.document.levels.flatMap((l) => l.tasks ?? []).find((x) => x.name === task);
      return t.target ?? t.parameters?.target;
    };
    try {
      const box = await sceneBox(page);
      await framed("interactive at 1440×900");
      await sleep(2000); // the gizmos drawn
      let ok = 0;
      const misses = [];
      for (let i = 0; i < 5; i++) {
        const v = await view();
        const g = v.gizmos.find((x) => x.task === "left_reach" && x.field === "target");
        assert.ok(g, "the left target has a gizmo");
        const at = (p) => { const q = project(v.cam, p); return [box.x + q.x, box.y + q.y]; };
        const origin = at(g.position);
        // the arrow that looks longest on screen; pressed at 70 % of its length
        const arrows = [0, 1, 2].map((k) => {
          const tip = g.position.map((c, j) => c + (j === k ? 0.7 * g.scale : 0));
          const p = at(tip);
          return { k, p, len: Math.hypot(p[0] - origin[0], p[1] - origin[1]) };
        }).sort((a, b) => b.len - a.len);
        const { p, len } = arrows[0];
        const dir = [(p[0] - origin[0]) / len, (p[1] - origin[1]) / len];
        const sign = i % 2 === 0 ? 1 : -1; // back and forth: the target stays in reach
        const before = { t: await target("left_reach"), edits: v.gizmo_edits, cam: v.cam };
        await mouseDrag(page, p, [p[0] + sign * 60 * dir[0], p[1] + sign * 60 * dir[1]]);
        const after = await waitFor(`drag ${i + 1}: the edit arrives`, async () => {
          const s = await srv.get("/api/scene");
          return s.gizmo_edits > before.edits ? s : false;
        }, 8000).catch(() => null);
        const now = await target("left_reach");
        const cam = (await view()).cam;
        const turned = moved(cam.position, before.cam.position, 1e-3) || moved(cam.look_at, before.cam.look_at, 1e-3);
        if (after && moved(now, before.t, 0.005) && !turned) ok++;
        else misses.push(`drag ${i + 1}: edit ${Boolean(after)}, target ${before.t} → ${now}, camera turned ${turned}`);
        await sleep(800); // the overlays rebuilt at the new target
      }
      await shot(page, "scene-gizmo-drags");
      assert.equal(ok, 5, `5 of 5 drags move the target without turning the camera (${misses.join("; ")})`);
      assert.deepEqual(errors, [], "no uncaught page errors");
    } finally {
      await page.close();
    }
  });

  it("the split between scene and plots drags, and a reload keeps it", async () => {
    const page = await open(browser, server, { errors, width: 1280, height: 720 });
    const heights = () => page.evaluate(() => ["scene", "plot-violations"].map((id) => document.getElementById(id).getBoundingClientRect().height));
    try {
      const [scene0] = await heights();
      const h = await page.locator(tid("split-handle")).boundingBox();
      const [x, y] = [h.x + h.width / 2, h.y + h.height / 2];
      await mouseDrag(page, [x, y], [x, y + 80]);
      const [scene1, plot1] = await heights();
      assert.ok(Math.abs(scene1 - scene0 - 80) < 12, `the scene grew by the drag (${scene0} → ${scene1} px)`);
      assert.ok(plot1 >= 50, `the plots keep room (${plot1} px)`);
      await page.reload();
      await page.locator(tid("level-1")).waitFor();
      const [scene2] = await heights();
      assert.ok(Math.abs(scene2 - scene1) < 2, `the split is remembered (${scene1} → ${scene2} px)`);
    } finally {
      await page.evaluate(() => localStorage.clear()); // the next tests see the default split
      await page.close();
    }
  });
});
