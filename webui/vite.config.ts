import { defineConfig } from "vitest/config";

// `npm run dev` proxies the API of a `taskstack serve` on :8000 (TASKSTACK_API to change it).
const api = process.env.TASKSTACK_API ?? "http://127.0.0.1:8000";

export default defineConfig({
  server: {
    proxy: {
      "/api": api,
      "/ws": { target: api.replace(/^http/, "ws"), ws: true },
    },
  },
  build: { outDir: "dist", emptyOutDir: true, chunkSizeWarningLimit: 800 },
  test: { include: ["tests/**/*.test.ts"], environment: "node" },
});
