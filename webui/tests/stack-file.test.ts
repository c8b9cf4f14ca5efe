import { describe, expect, it } from "vitest";
import type { StackDocument } from "../src/api";
import { exportStack, ImportError, importStack } from "../src/stack-file";

const doc: StackDocument = {
  name: "interactive",
  robot: "dual_iiwa",
  variables: null,
  solver: { method: "wlp-adaptive", regularization: "l1", qp_backend: "daqp", ts: 0.005, rate_bound: null, gamma: null },
  levels: [
    { name: "limits", gamma: null, tasks: [{ name: "velocity_limits", enabled: true, type: "joint_velocity_limit", joints: null, limit: 0.87 }] },
    { name: "left_target", gamma: 1000, tasks: [{ name: "left_reach", enabled: false, type: "frame_position", frame: "left_tool", target: [0.3, -0.24, 0.4], gain: 2, axes: ["x", "y", "z"] }] },
  ],
};

describe("export and import of a stack", () => {
  it("round-trips through JSON and YAML exactly", () => {
    for (const f of ["json", "yaml"] as const) expect(importStack(exportStack(doc, f))).toEqual(doc);
    expect(exportStack(doc, "yaml")).toMatch(/^name: interactive$/m);
  });

  it("takes a GET /api/stack reply or a preset file too", () => {
    expect(importStack(JSON.stringify({ version: 3, document: doc, disabled: [], timeline: false }))).toEqual(doc);
    expect(importStack(`name: p\nmodel: iiwa\nstack:\n  name: s\n  levels:\n    - name: limits\n      tasks: []\n`)).toEqual({ name: "s", levels: [{ name: "limits", tasks: [] }] });
  });

  it("says what is wrong with something that is not a stack", () => {
    expect(() => importStack("  ")).toThrow(ImportError);
    expect(() => importStack("{ nope")).toThrow(/not JSON or YAML/);
    expect(() => importStack("a: 1")).toThrow(/no stack in it/);
    expect(() => importStack("[1, 2]")).toThrow(/no stack in it/);
  });
});
