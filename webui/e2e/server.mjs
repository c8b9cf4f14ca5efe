// Start a real `taskstack serve` (or `python -m taskstack.server.serve`) on free ports; stop it cleanly.
import { spawn, spawnSync } from "node:child_process";
import { existsSync } from "node:fs";
import { createServer } from "node:net";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

export const REPO = resolve(dirname(fileURLToPath(import.meta.url)), "..", "..");
// `npm run build` writes the page into the `taskstack.server` package, where the server finds it.
export const WEBUI_DIST = join(REPO, "server", "web");

export function freePort() {
  return new Promise((ok, fail) => {
    const s = createServer();
    s.unref();
    s.on("error", fail);
    s.listen(0, "127.0.0.1", () => {
      const { port } = s.address();
      s.close(() => ok(port));
    });
  });
}

/** The command that runs the server: `taskstack serve` if the CLI has it, else the module. */
function serveCommand() {
  const venv = join(REPO, ".venv", "bin");
  const cli = process.env.TASKSTACK_CLI ?? join(venv, "taskstack");
  if (existsSync(cli) && spawnSync(cli, ["serve", "--help"], { stdio: "ignore" }).status === 0)
    return [cli, ["serve"]];
  const py = process.env.TASKSTACK_PYTHON ?? (existsSync(join(venv, "python")) ? join(venv, "python") : "python3");
  return [py, ["-m", "taskstack.server.serve"]];
}

/** `sessions` > 1: the one-simulation-per-visitor front (`--sessions`); it is up once
 *  `/api/sessions` answers (a visitor's session starts with its first `GET /`). */
export async function startServer({ preset, sessions, sessionIdle, timeoutMs = 30000 } = {}) {
  if (!existsSync(join(WEBUI_DIST, "index.html")))
    throw new Error(`no ${WEBUI_DIST}/index.html: run \`npm run build\` first`);
  const port = await freePort();
  const viserPort = await freePort();
  const [cmd, pre] = serveCommand();
  const args = [...pre, "--port", String(port), "--viser-port", String(viserPort)];
  if (preset) args.push("--preset", preset);
  if (sessions) args.push("--sessions", String(sessions));
  if (sessionIdle) args.push("--session-idle", String(sessionIdle));
  const proc = spawn(cmd, args, {
    cwd: REPO,
    env: { ...process.env, PYTHONUNBUFFERED: "1" },
    stdio: ["ignore", "pipe", "pipe"],
  });
  const reap = () => proc.exitCode === null && proc.kill("SIGKILL");
  process.once("exit", reap); // the runner interrupted: no server left behind
  let log = "";
  proc.stdout.on("data", (d) => (log += d));
  proc.stderr.on("data", (d) => (log += d));
  const url = `http://127.0.0.1:${port}`;
  const t0 = Date.now();
  for (;;) {
    if (proc.exitCode !== null) throw new Error(`server exited (${proc.exitCode}):\n${log}`);
    if (Date.now() - t0 > timeoutMs) {
      proc.kill("SIGKILL");
      throw new Error(`server not ready in ${timeoutMs} ms:\n${log}`);
    }
    try {
      const r = await fetch(`${url}${sessions > 1 ? "/api/sessions" : "/api/health"}`);
      if (r.ok) break;
    } catch {
      /* not yet */
    }
    await new Promise((r) => setTimeout(r, 150));
  }
  const stop = async () => {
    if (proc.exitCode !== null) return proc.exitCode;
    proc.kill("SIGTERM");
    const code = await Promise.race([
      new Promise((r) => proc.once("exit", (c) => r(c))),
      new Promise((r) => setTimeout(() => r("timeout"), 8000)),
    ]);
    if (code === "timeout") proc.kill("SIGKILL");
    return code;
  };
  // a port asked for can be taken meanwhile (an outgoing connection's ephemeral port): the
  // server then says which one it uses
  const used = /Viser port \d+ was busy, using (\d+)/.exec(log);
  const actualViser = used ? Number(used[1]) : viserPort;
  return { url, port, viserPort: actualViser, proc, stop, log: () => log, command: [cmd, ...args].join(" ") };
}

export async function getJSON(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`GET ${url}: ${r.status}`);
  return r.json();
}

/** A JSON request; resolves to {status, body} (no throw on 4xx: tests look at refusals). */
export async function send(url, method, body) {
  const r = await fetch(url, {
    method,
    headers: body === undefined ? {} : { "content-type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await r.text();
  return { status: r.status, body: text ? JSON.parse(text) : null };
}
