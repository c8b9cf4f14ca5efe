import { describe, expect, it } from "vitest";
import { jointLabel } from "../src/plots/joint-activity";

describe("joint-activity labels", () => {
  it("names each row by the robot's joint, j0, j1… until the names are known", () => {
    expect(jointLabel(["turntable", "left_joint1"], 1)).toBe("left_joint1");
    expect(jointLabel([], 3)).toBe("j3");
    expect(jointLabel(["turntable"], 4)).toBe("j4");
  });
});
