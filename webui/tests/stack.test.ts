import { describe, expect, it } from "vitest";
import type { StackDocument, TaskSpec } from "../src/api";
import {
  conflictByTask,
  dropIndex,
  findTask,
  gammaToSlider,
  levelViolation,
  rowMeaning,
  sliderToGamma,
  stepLevel,
  uniqueTaskName,
  violationClass,
} from "../src/stack";

// the tests need only names: the other fields of a task do not matter here
const task = (name: string) => ({ name, type: "frame_position", frame: "f", target: [0, 0, 0] }) as unknown as TaskSpec;

/** hard level + 3 relaxable levels, like the presets */
function sample(): StackDocument {
  return {
    name: "s",
    levels: [
      { name: "limits", tasks: [task("vel"), task("acc")] },
      { name: "a", gamma: 100, tasks: [task("a1"), task("a2"), task("a3")] },
      { name: "b", tasks: [task("b1")] },
      { name: "c", tasks: [task("c1"), task("c2")] },
    ],
  };
}

describe("reading the stack", () => {
  it("finds tasks by name", () => {
    expect(findTask(sample(), "a3")).toEqual([1, 2]);
    expect(findTask(sample(), "zz")).toBeNull();
  });

  it("maps telemetry violations to levels by name and colours them", () => {
    const s = sample();
    const lv = ["c", "a", "b", "regularization"]; // the stream's order, not the document's
    expect(levelViolation(s, 2, lv, [1, 0, 0.5, 3])).toBe(0.5);
    expect(levelViolation(s, 1, lv, [1, 0, 0.5, 3])).toBe(0);
    expect(levelViolation(s, 0, lv, [1, 0, 0.5, 3])).toBeUndefined();
    expect(levelViolation(s, 1, undefined, undefined)).toBeUndefined();
    expect(violationClass(0)).toBe("ok");
    expect(violationClass(1e-9)).toBe("ok");
    expect(violationClass(1e-4)).toBe("warn");
    expect(violationClass(0.3)).toBe("bad");
    expect(violationClass(null)).toBe("bad");
    expect(violationClass(undefined)).toBe("unknown");
  });

  it("groups conflicting rows by task", () => {
    const m = conflictByTask([
      { task: "v", row: 8, joint: null, message: null },
      { task: "a", row: 8, joint: null, message: null },
      { task: "v", row: 3, joint: null, message: null },
    ]);
    expect([...m]).toEqual([["v", [8, 3]], ["a", [8]]]);
  });

  it("says which joint a joint-limit row is", () => {
    const all = { name: "v", type: "joint_velocity_limit", joints: null } as unknown as TaskSpec;
    const some = { name: "p", type: "joint_position_limit", joints: ["left_joint1", "left_joint2"] } as unknown as TaskSpec;
    expect(rowMeaning(all, 13)).toBe("j13");
    expect(rowMeaning(all, 1, ["turntable", "left_joint1"])).toBe("left_joint1");
    expect(rowMeaning(all, 2, ["turntable", "left_joint1"])).toBe("j2");
    expect(rowMeaning(some, 1, ["turntable", "left_joint1"])).toBe("left_joint2"); // its own list
    expect(rowMeaning(some, 1)).toBe("left_joint2");
    expect(rowMeaning(some, 5)).toBeNull();
    expect(rowMeaning(task("x"), 0)).toBeNull();
    expect(rowMeaning(null, 0)).toBeNull();
  });

  it("names a new task after its type, skipping names in use", () => {
    expect(uniqueTaskName(sample(), "reach")).toBe("reach");
    expect(uniqueTaskName(sample(), "a1")).toBe("a1_2");
    expect(uniqueTaskName(null, "x")).toBe("x");
  });
});

describe("forming move requests (the server applies them)", () => {
  it("dropIndex: before a chip, counted after the task left its level", () => {
    const s = sample();
    expect(dropIndex(s, "a1", 1, "a3")).toBe(1); // a2 a3 → before a3
    expect(dropIndex(s, "a3", 1, "a1")).toBe(0);
    expect(dropIndex(s, "c1", 1, "a2")).toBe(1);
    expect(dropIndex(s, "c1", 1, null)).toBeNull();
    expect(dropIndex(s, "a2", 1, "a2")).toBe(1); // dropped on itself: stays
    expect(dropIndex(s, "a2", 2, "a2")).toBeNull();
    expect(dropIndex(s, "c1", 4, null)).toBeNull(); // new level
  });

  it("stepLevel: one level up or down, a new lowest level, the hard level locked (what the move does is the server's)", () => {
    const s = sample();
    expect(stepLevel(s, "vel", 1)).toBeNull();
    expect(stepLevel(s, "a1", -1)).toBeNull(); // not into the hard level by a click
    expect(stepLevel(s, "a1", 1)).toBe(2);
    expect(stepLevel(s, "b1", -1)).toBe(1);
    expect(stepLevel(s, "c1", 1)).toBe(4); // a new lowest level
    expect(stepLevel(s, "nope", 1)).toBeNull();
  });

  it("maps the log slider to γ and back", () => {
    expect(sliderToGamma(2)).toBe(100);
    expect(sliderToGamma(gammaToSlider(150))).toBe(150);
    expect(gammaToSlider(1e9)).toBe(6);
    expect(gammaToSlider(1e-9)).toBe(-2);
    expect(sliderToGamma(-1.5)).toBeCloseTo(0.0316, 6);
  });
});
