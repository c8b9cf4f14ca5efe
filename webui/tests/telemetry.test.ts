import { describe, expect, it } from "vitest";
import type { TelemetryMessage } from "../src/api";
import { LOG_FLOOR, TelemetryBuffer } from "../src/telemetry";

function msg(t: number, extra: Partial<TelemetryMessage> = {}): TelemetryMessage {
  return {
    type: "telemetry", preset: "p", version: 1, generation: 1, paused: false, step: Math.round(t / 0.005),
    t, failures: 0, realtime_factor: 1, events: [], levels: ["a", "b", "regularization"],
    violations: [0, 0.5, null], joints_actuated: 7, solver_time_s: 0.0002, qdot_cmd: [0.1, -0.2],
    ...extra,
  };
}

describe("TelemetryBuffer", () => {
  it("keeps the last 10 s of simulated time as columns", () => {
    const b = new TelemetryBuffer(10);
    for (let k = 0; k <= 600; k++) b.push(msg(k * 0.04));
    expect(b.lastT).toBeCloseTo(24);
    expect(b.t[0]).toBeGreaterThanOrEqual(14 - 1e-9);
    expect(b.violations).toHaveLength(3);
    expect(b.violations[0].every((v) => v === LOG_FLOOR)).toBe(true); // 0 on a log axis
    expect(b.violations[2][0]).toBeNull();
    expect(b.solveUs[0]).toBeCloseTo(200);
    expect(b.qdot.map((c) => c[0])).toEqual([0.1, -0.2]);
    for (const col of [b.joints, b.solveUs, ...b.violations, ...b.qdot]) expect(col).toHaveLength(b.t.length);
  });

  it("clears on reset (time going back) and on a new generation (preset)", () => {
    const b = new TelemetryBuffer(10);
    for (let k = 0; k < 10; k++) b.push(msg(k * 0.1));
    b.push(msg(0.05));
    expect(b.t).toEqual([0.05]);
    b.push(msg(0.1, { generation: 2 }));
    expect(b.t).toEqual([0.1]);
  });

  it("skips repeated steps (paused) and messages before the first step", () => {
    const b = new TelemetryBuffer(10);
    b.push({ ...msg(0), levels: undefined });
    expect(b.t).toHaveLength(0);
    b.push(msg(1));
    b.push(msg(1, { paused: true }));
    expect(b.t).toEqual([1]);
  });

  it("rebuilds the series layout when the levels change", () => {
    const b = new TelemetryBuffer(10);
    b.push(msg(1));
    const layout = b.layout;
    b.push(msg(1.1, { levels: ["b", "a", "regularization"] }));
    expect(b.layout).toBe(layout + 1);
    expect(b.levels).toEqual(["b", "a", "regularization"]);
    expect(b.t).toEqual([1.1]);
  });
});
