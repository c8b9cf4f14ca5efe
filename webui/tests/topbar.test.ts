import { describe, expect, it } from "vitest";
import { phaseText, presetDescription } from "../src/topbar";
import { targetFromPose } from "../src/pose-target";

describe("the top bar", () => {
  it("numbers timeline segments from 1, as the letter does (t = 3.38 s is the 4th of 4)", () => {
    const p = phaseText({ kind: "segment", index: 4, count: 4, name: "vy_zero ≻ vx_stretch", since: 3, until: null });
    expect(p.text).toBe("segment 4/4 · from 3 s · vy_zero ≻ vx_stretch");
  });

  it("names the assembly cycle and its direction", () => {
    const p = phaseText({ kind: "cycle", index: 2, count: null, name: "returning (progress back)", since: 15, until: 20 });
    expect(p.text).toBe("cycle 2 · returning (progress back) · 15–20 s");
    expect(phaseText(null).text).toBe("");
  });

  it("shows the description of the preset the stream reports", () => {
    const list = { current: "a", presets: [{ name: "b", description: "two arms", model: "m", robot: { name: "m", label: "M" } }] };
    expect(presetDescription(list, "b")).toBe("two arms");
    expect(presetDescription(list, "a")).toBe("");
  });
});

describe("targets from the current pose", () => {
  const poses = [{ name: "flange", position: [0.300004, -0.24, 0.4], orientation: [0, 1, 0, 0] }];
  it("a position target is where the frame is, an orientation target how it is turned", () => {
    expect(targetFromPose("frame_position", "flange", poses)).toEqual([0.3, -0.24, 0.4]);
    expect(targetFromPose("frame_orientation", "flange", poses)).toEqual([0, 1, 0, 0]);
  });
  it("nothing for other task types or an unknown frame", () => {
    expect(targetFromPose("frame_linear_velocity", "flange", poses)).toBeNull();
    expect(targetFromPose("frame_position", "nope", poses)).toBeNull();
  });
});
