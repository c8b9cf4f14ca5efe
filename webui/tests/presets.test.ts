import { describe, expect, it } from "vitest";
import { byModel, modelLabel } from "../src/presets";

describe("robot picker grouping", () => {
  it("groups presets by model, in the order they come", () => {
    const g = byModel([
      { name: "didactical", description: "", model: "iiwa" },
      { name: "dual_arm_assembly", description: "", model: "dual_iiwa" },
      { name: "interactive", description: "", model: "dual_iiwa" },
      { name: "ur5_reach", description: "", model: "ur5" },
    ]);
    expect(g.map((x) => [x.model, x.presets.map((p) => p.name)])).toEqual([
      ["iiwa", ["didactical"]],
      ["dual_iiwa", ["dual_arm_assembly", "interactive"]],
      ["ur5", ["ur5_reach"]],
    ]);
    expect(g[1].label).toBe("Dual KUKA iiwa14 (turntable)");
    expect(modelLabel("some_new_arm")).toBe("some new arm");
  });
});
