import { describe, expect, it } from "vitest";
import { activityColor, levelColorOf, levelColors, PALETTE } from "../src/plots/colors";

describe("colours", () => {
  it("a level keeps its colour by name, whatever its position", () => {
    levelColors.assign(["test-a", "test-b"]); // the levels of one stack: distinct colours
    const a = levelColorOf("test-a"), b = levelColorOf("test-b");
    expect(a).not.toBe(b);
    expect(levelColorOf("test-b")).toBe(b);
    expect(levelColorOf("test-a")).toBe(a);
    expect(PALETTE).toContain(a);
  });

  it("joint activity: white exactly at rest, a visible tint for any motion, darkest at full scale", () => {
    expect(activityColor(0, 1)).toBe("#ffffff");
    expect(activityColor(1e-9, 1)).toBe("#ffffff");
    expect(activityColor(null, 1)).toBe("#f3f4f6");
    expect(activityColor(1e-3, 1)).not.toBe("#ffffff");
    expect(activityColor(-2, 1)).toBe("rgb(30, 58, 138)");
  });
});
