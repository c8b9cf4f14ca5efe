/** Failed steps of robot A, as the server counts them (`failure_counts` of the telemetry
 *  message and of GET /api/health): the counter beside the status badge and the rows of its
 *  list — the last failures with their time and message, the counts per status and fallback. */
import type { FailureReport } from "./api";

export interface FailureCounter {
  text: string;
  title: string;
  cls: string;
}

export interface FailureRow {
  /** wall-clock time of the step, hh:mm:ss (local) */
  time: string;
  /** simulated time and step */
  at: string;
  status: string;
  fallback: string;
  message: string;
}

const FALLBACK_TEXT: Record<string, string> = {
  none: "solved",
  hard_level: "hard-level stop",
  brake: "brake",
};

function counts(by: Record<string, number>, skip = ""): string {
  const parts = Object.entries(by)
    .filter(([k, n]) => k !== skip && n > 0)
    .sort((a, b) => b[1] - a[1])
    .map(([k, n]) => `${FALLBACK_TEXT[k] ?? k} ${n}`);
  return parts.join(", ");
}

function percent(failed: number, steps: number): string {
  if (steps === 0) return "0 %";
  const p = (100 * failed) / steps;
  return `${p < 0.1 && p > 0 ? p.toFixed(2) : p.toFixed(1)} %`;
}

/** The counter: failed steps of the last minute (and since the session started). */
export function failureCounter(r: FailureReport | null | undefined): FailureCounter {
  if (!r) return { text: "failures –", title: "failed steps: not reported yet", cls: "failures" };
  const m = r.last_minute;
  const s = r.since_session_start;
  const title =
    `failed steps of robot A — last ${r.window_s} s: ${m.failed} of ${m.steps} (${percent(m.failed, m.steps)})` +
    (m.failed ? ` [${counts(m.by_status)}; ${counts(m.by_fallback, "none")}]` : "") +
    `; since the preset was loaded: ${s.failed} of ${s.steps}` +
    `; since the server started: ${r.since_server_start.failed} of ${r.since_server_start.steps}. Click for the last failures.`;
  const cls = m.failed === 0 ? "failures ok" : m.by_fallback.brake ? "failures bad" : "failures warn";
  return { text: `⚠ ${m.failed}/min · ${s.failed}`, title, cls };
}

function clock(unixS: number): string {
  const d = new Date(unixS * 1000);
  const two = (n: number) => String(n).padStart(2, "0");
  return `${two(d.getHours())}:${two(d.getMinutes())}:${two(d.getSeconds())}`;
}

/** The last failures, newest first. */
export function failureRows(r: FailureReport | null | undefined): FailureRow[] {
  if (!r) return [];
  return [...r.recent].reverse().map((n) => ({
    time: clock(n.wall_time),
    at: `t = ${n.t.toFixed(3)} s · step ${n.step}`,
    status: n.status,
    fallback: FALLBACK_TEXT[n.fallback] ?? n.fallback,
    message: n.message,
  }));
}

/** One line per span: failed of steps, by status and by fallback. */
export function failureSummary(r: FailureReport): string[] {
  const line = (label: string, c: FailureReport["last_minute"]) =>
    `${label}: ${c.failed} of ${c.steps} (${percent(c.failed, c.steps)})` +
    (c.failed ? ` — ${counts(c.by_status)}; ${counts(c.by_fallback, "none")}` : "");
  return [
    line(`last ${r.window_s} s`, r.last_minute),
    line("since the preset was loaded", r.since_session_start),
    line("since the server started", r.since_server_start),
  ];
}
