import { describe, expect, it } from "vitest";
import type { PresetInfo } from "../src/api";
import { byModel } from "../src/presets";

const preset = (name: string, model: string, label: string): PresetInfo => ({
  name,
  description: "",
  model,
  robot: { name: model, label },
});

describe("robot picker grouping", () => {
  it("groups presets by robot, in the order they come, labelled by the server", () => {
    const g = byModel([
      preset("didactical", "iiwa", "KUKA iiwa14"),
      preset("dual_arm_assembly", "dual_iiwa", "Dual KUKA iiwa14 (turntable)"),
      preset("interactive", "dual_iiwa", "Dual KUKA iiwa14 (turntable)"),
      preset("ur5_reach", "ur5", "UR5"),
    ]);
    expect(g.map((x) => [x.model, x.presets.map((p) => p.name)])).toEqual([
      ["iiwa", ["didactical"]],
      ["dual_iiwa", ["dual_arm_assembly", "interactive"]],
      ["ur5", ["ur5_reach"]],
    ]);
    expect(g.map((x) => x.label)).toEqual(["KUKA iiwa14", "Dual KUKA iiwa14 (turntable)", "UR5"]);
  });

  it("shows a robot the page has never heard of with the server's label", () => {
    expect(byModel([preset("p", "some_new_arm", "Some New Arm")])[0].label).toBe("Some New Arm");
  });
});
