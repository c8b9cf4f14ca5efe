// The README's screenshots: a real `taskstack serve`, the ghost on (B: slp), the 3D scene
// shown, after 12 s of the dual-arm cycle, at 1440×900, 1280×720 and 900×800 (one column, the
// page scrolls) → docs/screenshots/playground-<w>x<h>.png. `npm run screenshot [DIR]` (after
// `npm run build`).
import { mkdirSync } from "node:fs";
import { join } from "node:path";
import { launch } from "../e2e/browser.mjs";
import { REPO, send, startServer } from "../e2e/server.mjs";

const SIZES = [[1440, 900], [1280, 720], [900, 800]];
const dir = process.argv[2] ?? join(REPO, "docs", "screenshots");
mkdirSync(dir, { recursive: true });
const server = await startServer();
const browser = await launch();
try {
  const on = await send(`${server.url}/api/ghost`, "PUT", { method: "slp", regularization: "l1" });
  if (on.status !== 200) throw new Error(`PUT /api/ghost: ${on.status}`);
  for (const [width, height] of SIZES) {
    const page = await browser.ctx.newPage();
    await page.setViewportSize({ width, height });
    await page.goto(server.url);
    await page.getByTestId("ghost-toggle").waitFor();
    await page.waitForTimeout(12000); // the scene loads and frames the robot, the plots fill
    // headless Chromium renders WebGL in software and Viser says so: not what a user sees
    for (const frame of page.frames().filter((f) => f !== page.mainFrame()))
      await frame.evaluate(() => {
        for (const b of document.querySelectorAll(".mantine-Notification-closeButton")) b.click();
      }).catch(() => {});
    await page.waitForTimeout(500);
    const out = join(dir, `playground-${width}x${height}.png`);
    await page.screenshot({ path: out });
    console.log(`wrote ${out}`);
    await page.close();
  }
} finally {
  await browser.close();
  await server.stop();
}
