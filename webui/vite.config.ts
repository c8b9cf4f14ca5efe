import { copyFileSync, existsSync, mkdirSync } from "node:fs";
import { basename, join, resolve } from "node:path";
import type { Plugin } from "vite";
import { defineConfig } from "vitest/config";

// `npm run dev` proxies the API of a `taskstack serve` on :8000 (TASKSTACK_API to change it).
const api = process.env.TASKSTACK_API ?? "http://127.0.0.1:8000";

// Built into the `taskstack.server` package: the editable install and the wheel both find the
// page next to the code that serves it (server/api/app.py).
const OUT_DIR = "../server/web";

// What `/docs` (Swagger UI) and `/redoc` (ReDoc) load, with the licences that go with it:
// npm package → files, copied to <OUT_DIR>/vendor/<folder>/ so the docs need no CDN.
const DOCS_ASSETS: Record<string, { folder: string; files: string[] }> = {
  "swagger-ui-dist": {
    folder: "swagger-ui",
    files: ["swagger-ui-bundle.js", "swagger-ui.css", "favicon-32x32.png", "LICENSE", "NOTICE",
      "swagger-ui-bundle.js.LICENSE.txt"],
  },
  redoc: {
    folder: "redoc",
    files: ["bundles/redoc.standalone.js", "bundles/redoc.standalone.js.LICENSE.txt", "LICENSE"],
  },
};

/** After `vite build` has written the page, copy {@link DOCS_ASSETS} into its vendor/ folder. */
function docsAssets(): Plugin {
  let root = ".";
  let outDir = OUT_DIR;
  return {
    name: "taskstack-docs-assets",
    apply: "build",
    configResolved(config) {
      root = config.root;
      outDir = resolve(config.root, config.build.outDir);
    },
    closeBundle() {
      for (const [pkg, { folder, files }] of Object.entries(DOCS_ASSETS)) {
        const dest = join(outDir, "vendor", folder);
        mkdirSync(dest, { recursive: true });
        for (const file of files) {
          const src = join(root, "node_modules", pkg, file);
          if (!existsSync(src)) throw new Error(`${src} is missing: run \`npm ci\` in webui/`);
          copyFileSync(src, join(dest, basename(file)));
        }
      }
    },
  };
}

export default defineConfig({
  // Relative asset URLs: the page also runs under a visitor's session path (`/s/{id}/`) and
  // behind a reverse proxy's prefix.
  base: "./",
  server: {
    proxy: {
      "/api": api,
      "/ws": { target: api.replace(/^http/, "ws"), ws: true },
    },
  },
  build: { outDir: OUT_DIR, emptyOutDir: true, chunkSizeWarningLimit: 800 },
  plugins: [docsAssets()],
  test: { include: ["tests/**/*.test.ts"], environment: "node" },
});
