import { describe, expect, it } from "vitest";
import type { FailureReport } from "../src/api";
import { failureCounter, failureRows, failureSummary } from "../src/failures";

const span = (steps: number, failed: number, by_status: Record<string, number>, by_fallback: Record<string, number>) => ({
  steps, failed, by_status, by_fallback,
});

const report: FailureReport = {
  window_s: 60,
  last_minute: span(12000, 30, { time_limit: 28, infeasible_hard: 2 }, { none: 11970, hard_level: 28, brake: 2 }),
  since_session_start: span(40000, 120, { time_limit: 120 }, { none: 39880, hard_level: 120 }),
  since_server_start: span(90000, 300, { time_limit: 300 }, { none: 89700, hard_level: 300 }),
  server_started: 1_700_000_000,
  session_started: 1_700_000_100,
  recent: [
    { step: 10, t: 0.05, wall_time: 1_700_000_200, status: "time_limit", fallback: "hard_level", message: "time_limit: WLP: time limit (safe stop: hard_level)" },
    { step: 11, t: 0.055, wall_time: 1_700_000_201, status: "infeasible_hard", fallback: "brake", message: "infeasible_hard: hard level infeasible (safe stop: brake)" },
  ],
};

describe("failure accounting", () => {
  it("shows the last minute's failures and the session's beside the badge", () => {
    const c = failureCounter(report);
    expect(c.text).toBe("⚠ 30/min · 120");
    expect(c.cls).toBe("failures bad"); // a brake in the last minute
    expect(c.title).toContain("30 of 12000 (0.3 %)");
    expect(c.title).toContain("time_limit 28, infeasible_hard 2");
    expect(c.title).toContain("hard-level stop 28, brake 2");
    expect(c.title).toContain("since the server started: 300 of 90000");
    const calm = failureCounter({ ...report, last_minute: span(100, 0, {}, { none: 100 }) });
    expect(calm.cls).toBe("failures ok");
    expect(failureCounter(null).text).toBe("failures –");
  });

  it("lists the last failures newest first with their time and message", () => {
    const rows = failureRows(report);
    expect(rows.map((r) => r.status)).toEqual(["infeasible_hard", "time_limit"]);
    expect(rows[0].time).toMatch(/^\d\d:\d\d:\d\d$/);
    expect(rows[0].at).toBe("t = 0.055 s · step 11");
    expect(rows[0].fallback).toBe("brake");
    expect(rows[1].message).toBe("time_limit: WLP: time limit (safe stop: hard_level)");
    expect(failureRows(undefined)).toEqual([]);
  });

  it("sums each span by status and fallback", () => {
    const lines = failureSummary(report);
    expect(lines).toHaveLength(3);
    expect(lines[0]).toBe("last 60 s: 30 of 12000 (0.3 %) — time_limit 28, infeasible_hard 2; hard-level stop 28, brake 2");
    expect(lines[2]).toContain("since the server started: 300 of 90000");
  });
});
