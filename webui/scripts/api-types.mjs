// The page's API types, generated from openapi.json by openapi-typescript (a kept library).
//   node scripts/api-types.mjs          write src/generated/api.ts
//   node scripts/api-types.mjs --check  exit 1 when src/generated/api.ts is not what the
//                                       generator makes of openapi.json now (npm test runs it)
import { spawnSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync, existsSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const SCHEMA = join(ROOT, "openapi.json");
const OUT = join(ROOT, "src", "generated", "api.ts");
const CLI = join(ROOT, "node_modules", ".bin", "openapi-typescript");

function generate() {
  const dir = mkdtempSync(join(tmpdir(), "taskstack-api-"));
  try {
    const tmp = join(dir, "api.ts");
    const run = spawnSync(CLI, [SCHEMA, "--output", tmp], { encoding: "utf8" });
    if (run.status !== 0) {
      process.stderr.write(run.stdout + run.stderr);
      process.exit(2);
    }
    return readFileSync(tmp, "utf8");
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}

const text = generate();
if (process.argv.includes("--check")) {
  const kept = existsSync(OUT) ? readFileSync(OUT, "utf8") : "";
  if (kept !== text) {
    const a = kept.split("\n"), b = text.split("\n");
    let i = 0;
    while (i < a.length && i < b.length && a[i] === b[i]) i++;
    console.error(`src/generated/api.ts is not current with openapi.json (first difference at line ${i + 1}:`);
    console.error(`  kept:      ${a[i] ?? "<end>"}\n  generated: ${b[i] ?? "<end>"})`);
    console.error("run `npm run gen:api` (after `python -m taskstack.server.api.schema webui/openapi.json`)");
    process.exit(1);
  }
  console.log("src/generated/api.ts is current with openapi.json");
} else {
  writeFileSync(OUT, text);
  console.log(`wrote ${OUT}`);
}
