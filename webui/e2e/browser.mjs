// Debian's chromium driven by playwright-core (no browser download).
import { chromium } from "playwright-core";
import { mkdtempSync, rmSync, existsSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

export const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";

export async function launch() {
  if (!existsSync(CHROMIUM))
    throw new Error(`${CHROMIUM} missing: apt-get install -y chromium (or set CHROMIUM)`);
  const dir = mkdtempSync(join(tmpdir(), "taskstack-chromium-"));
  const ctx = await chromium.launchPersistentContext(dir, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1280, height: 800 },
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
  return { ctx, close: async () => { await ctx.close(); rmSync(dir, { recursive: true, force: true }); } };
}

/**
 * Drag `source` onto `target` with real mouse input sent through CDP. (Playwright's dragTo
 * evaluates in every frame first, and the cross-origin Viser iframe can stall it.)
 * `at` / `from`: positions inside the target / source (default: their centres).
 */
export async function drag(page, source, target, at, from) {
  let a, b, x0, y0, x1, y1;
  const hits = (loc, x, y) => loc.evaluate((el, [x, y]) => el.contains(document.elementFromPoint(x, y)), [x, y]);
  for (let attempt = 0; ; attempt++) {
    try {
      // the panel re-renders when another edit lands, and the page may move between measuring
      // and pressing: measure again until both points are on the elements
      await source.scrollIntoViewIfNeeded({ timeout: 3000 });
      a = await source.boundingBox({ timeout: 3000 });
      b = await target.boundingBox({ timeout: 3000 });
      if (!a || !b) throw new Error("drag: source or target not visible");
      x0 = a.x + (from?.x ?? a.width / 2), y0 = a.y + (from?.y ?? a.height / 2);
      x1 = b.x + (at?.x ?? b.width / 2), y1 = b.y + (at?.y ?? b.height / 2);
      if (!(await hits(source, x0, y0)) || !(await hits(target, x1, y1))) throw new Error("drag: the points are not on the source and the target");
      break;
    } catch (err) {
      if (attempt >= 4) throw err;
      await new Promise((r) => setTimeout(r, 200));
    }
  }
  const cdp = await page.context().newCDPSession(page);
  const send = (type, x, y, extra = {}) =>
    cdp.send("Input.dispatchMouseEvent", { type, x, y, button: "left", ...extra });
  await send("mouseMoved", x0, y0, { button: "none" });
  await send("mousePressed", x0, y0, { buttons: 1, clickCount: 1 });
  const steps = 8;
  for (let i = 1; i <= steps; i++)
    await send("mouseMoved", x0 + ((x1 - x0) * i) / steps, y0 + ((y1 - y0) * i) / steps, { buttons: 1 });
  await send("mouseReleased", x1, y1, { buttons: 0, clickCount: 1 });
  await cdp.detach();
}
