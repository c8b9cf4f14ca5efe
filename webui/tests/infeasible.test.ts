import { describe, expect, it } from "vitest";
import { conflictMessages } from "../src/panels/infeasible";
import { conflictByTask } from "../src/stack";

describe("conflict by task and joint", () => {
  const rows = [
    { task: "pl_x", row: 0, joint: "left_joint4", message: "pl_x[left_joint4]: q = 1.7 outside [1.0, 1.5] and the rate bound 5.0 rad/s² cannot bring it back within one step" },
    { task: "rate_bound", row: 4, joint: "left_joint4", message: "pl_x[left_joint4]: q = 1.7 outside [1.0, 1.5] and the rate bound 5.0 rad/s² cannot bring it back within one step" },
    { task: "pl_x", row: 0, joint: "left_joint4", message: "pl_x[left_joint4]: q = 1.7 outside [1.0, 1.5] and the rate bound 5.0 rad/s² cannot bring it back within one step" },
    { task: "velocity_limits", row: 2, joint: null, message: null },
  ];
  it("marks every task of the conflict (its chip) by name", () => {
    expect([...conflictByTask(rows).keys()].sort()).toEqual(["pl_x", "rate_bound", "velocity_limits"]);
  });
  it("gives each task's messages once, none for a row without one", () => {
    expect(conflictMessages(rows, "pl_x")).toHaveLength(1);
    expect(conflictMessages(rows, "pl_x")[0]).toContain("pl_x[left_joint4]");
    expect(conflictMessages(rows, "velocity_limits")).toEqual([]);
  });
});
