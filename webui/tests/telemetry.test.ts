import { describe, expect, it } from "vitest";
import type { TelemetryMessage } from "../src/telemetry-message";
import { LOG_FLOOR, TelemetryBuffer } from "../src/telemetry";

function msg(t: number, extra: Partial<TelemetryMessage> = {}): TelemetryMessage {
  return {
    type: "telemetry", preset: "p", version: 1, generation: 1, paused: false, step: Math.round(t / 0.005),
    t, failures: 0, realtime_factor: 1, events: [], levels: ["a", "b", "regularization"],
    violations: [0, 0.5, null], joints_actuated: 7, solver_time_s: 0.0002, qdot_cmd: [0.1, -0.2],
    ...extra,
  };
}

const ghost = (t: number, extra: Partial<TelemetryMessage["ghost"]> = {}) => ({
  step: 1, t, method: "slp" as const, regularization: "l1" as const, gamma: null, qp_backend: "daqp" as const,
  levels: ["b", "a", "regularization"], violations: [2, 1e-12, 3], joints_actuated: 5, solver_time_s: 0.001, ...extra,
});

describe("TelemetryBuffer", () => {
  it("keeps the last 10 s of simulated time as columns", () => {
    const b = new TelemetryBuffer(10);
    for (let k = 0; k <= 600; k++) b.push(msg(k * 0.04));
    expect(b.lastT).toBeCloseTo(24);
    expect(b.t[0]).toBeGreaterThanOrEqual(14 - 1e-9);
    expect(b.a.violations).toHaveLength(3);
    expect(b.a.violations[0].every((v) => v === LOG_FLOOR)).toBe(true); // 0 on a log axis
    expect(b.a.violations[2][0]).toBeNull();
    expect(b.a.solveUs[0]).toBeCloseTo(200);
    expect(b.qdot.map((c) => c[0])).toEqual([0.1, -0.2]);
    expect(b.b.joints.every((v) => v === null)).toBe(true); // no ghost
    expect(b.ghostSeen).toBe(false);
    for (const col of [b.a.joints, b.a.solveUs, b.b.joints, ...b.a.violations, ...b.b.violations, ...b.qdot])
      expect(col).toHaveLength(b.t.length);
  });

  it("samples the ghost at the same messages, its levels matched by name", () => {
    const b = new TelemetryBuffer(10);
    b.push(msg(1));
    b.push(msg(1.1, { ghost: ghost(1.1) }));
    expect(b.ghostSeen).toBe(true);
    expect(b.b.joints).toEqual([null, 5]);
    expect(b.b.violations[0]).toEqual([null, LOG_FLOOR]); // level a: 1e-12 → the floor
    expect(b.b.violations[1]).toEqual([null, 2]); // level b
    expect(b.b.solveUs[1]).toBeCloseTo(1000);
  });

  it("forgets the ghost once its samples left the window", () => {
    const b = new TelemetryBuffer(1);
    b.push(msg(0, { ghost: ghost(0) }));
    for (let k = 1; k <= 30; k++) b.push(msg(k * 0.1));
    expect(b.ghostSeen).toBe(false);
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

  it("a priority change keeps the history: each level its column, by name", () => {
    const b = new TelemetryBuffer(10);
    b.push(msg(1));
    const layout = b.layout;
    b.push(msg(1.1, { levels: ["new", "b", "a", "regularization"], violations: [7, 0.5, 0, 1] }));
    expect(b.layout).toBe(layout + 1);
    expect(b.levels).toEqual(["new", "b", "a", "regularization"]);
    expect(b.t).toEqual([1, 1.1]);
    expect(b.a.violations).toEqual([[null, 7], [0.5, 0.5], [LOG_FLOOR, LOG_FLOOR], [null, 1]]);
    expect(b.b.violations.map((c) => c.length)).toEqual([2, 2, 2, 2]);
  });

  it("another robot (a different joint count) starts afresh", () => {
    const b = new TelemetryBuffer(10);
    b.push(msg(1));
    b.push(msg(1.1, { qdot_cmd: [0, 0, 0] }));
    expect(b.t).toEqual([1.1]);
    expect(b.qdot).toHaveLength(3);
  });

  it("keeps the joint names the server gives, and redraws when they change", () => {
    const b = new TelemetryBuffer(10);
    b.push(msg(1));
    expect(b.jointNames).toEqual([]);
    const before = b.layout;
    b.push(msg(1.1, { joints: ["turntable", "left_joint1"] }));
    expect(b.jointNames).toEqual(["turntable", "left_joint1"]);
    expect(b.layout).toBe(before + 1);
    b.push(msg(1.2, { joints: ["turntable", "left_joint1"] }));
    expect(b.layout).toBe(before + 1);
    expect(b.t).toEqual([1, 1.1, 1.2]); // names are not a new robot: the history stays
  });
});
