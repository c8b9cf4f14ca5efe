import { describe, expect, it } from "vitest";
import { stepBadge } from "../src/step-status";

describe("stepBadge", () => {
  it("says which safe stop acted and names the conflict", () => {
    expect(stepBadge("A", { status: "optimal", ok: true, fallback: "none" }).cls).toBe("pill ok");
    const stop = stepBadge("A", { status: "time_limit", ok: false, fallback: "hard_level" });
    expect(stop.text).toBe("A time_limit ⚠"); // short: the badge is never cut off
    expect(stop.title).toContain("hard-level stop");
    expect(stop.cls).toBe("pill warn");
    const brake = stepBadge("A", {
      status: "infeasible_hard", ok: false, fallback: "brake",
      conflict: [{ task: "position_limits", row: 4, joint: "left_joint4", message: "position_limits[left_joint4]: lower 1.5 > upper 1.0" }],
    });
    expect(brake.text).toBe("A infeasible_hard ⚠");
    expect(brake.title).toContain("brake");
    expect(brake.title).toContain("position_limits[left_joint4]: lower 1.5 > upper 1.0");
    expect(brake.cls).toBe("pill bad");
    expect(stepBadge("B", {}).text).toBe("B –");
  });
});
