// The README's screenshot: a real `taskstack serve`, the ghost on (B: slp), the 3D scene shown,
// 1280×800, after 12 s of the dual-arm cycle → docs/playground.png. `npm run screenshot`
// (after `npm run build`).
import { join } from "node:path";
import { launch } from "../e2e/browser.mjs";
import { REPO, send, startServer } from "../e2e/server.mjs";

const out = process.argv[2] ?? join(REPO, "docs", "playground.png");
const server = await startServer();
const browser = await launch();
try {
  const page = await browser.ctx.newPage();
  await page.goto(server.url);
  await page.getByTestId("ghost-toggle").waitFor();
  const on = await send(`${server.url}/api/ghost`, "PUT", { method: "slp", regularization: "l1" });
  if (on.status !== 200) throw new Error(`PUT /api/ghost: ${on.status}`);
  await page.waitForTimeout(12000);
  // headless Chromium renders WebGL in software and Viser says so: not what a user sees
  for (const frame of page.frames().filter((f) => f !== page.mainFrame()))
    await frame.evaluate(() => {
      for (const b of document.querySelectorAll(".mantine-Notification-closeButton")) b.click();
    }).catch(() => {});
  await page.waitForTimeout(300);
  await page.screenshot({ path: out });
  console.log(`wrote ${out}`);
} finally {
  await browser.close();
  await server.stop();
}
