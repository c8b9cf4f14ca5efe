import { describe, expect, it } from "vitest";
import {
  dropIndex,
  gammaToSlider,
  levelViolation,
  moveLevel,
  moveTask,
  newLevelName,
  setEnabled,
  setGamma,
  sliderToGamma,
  StackEditError,
  stepMove,
  violationClass,
  type StackDocument,
} from "../src/stack";

const task = (name: string) => ({ name, type: "frame_position" });

/** hard level + 3 relaxable levels, like the presets */
function sample(): StackDocument {
  return {
    name: "s",
    solver: { method: "wlp" },
    levels: [
      { name: "limits", tasks: [task("vel"), task("acc")] },
      { name: "a", gamma: 100, tasks: [task("a1"), task("a2"), task("a3")] },
      { name: "b", tasks: [task("b1")] },
      { name: "c", tasks: [task("c1"), task("c2")] },
    ],
  };
}

const names = (d: StackDocument) => d.levels.map((l) => `${l.name}:${l.tasks.map((t) => t.name).join(",")}`);

describe("moveTask (POST /api/stack/move)", () => {
  it("moves a task to another level, at the end by default", () => {
    const d = moveTask(sample(), "a1", 3);
    expect(names(d)).toEqual(["limits:vel,acc", "a:a2,a3", "b:b1", "c:c1,c2,a1"]);
  });

  it("inserts at an index of the target level", () => {
    const d = moveTask(sample(), "c2", 1, 0);
    expect(names(d)).toEqual(["limits:vel,acc", "a:c2,a1,a2,a3", "b:b1", "c:c1"]);
  });

  it("reorders inside a level (index counted after the task left)", () => {
    expect(names(moveTask(sample(), "a1", 1, 2))[1]).toBe("a:a2,a3,a1");
    expect(names(moveTask(sample(), "a3", 1, 0))[1]).toBe("a:a3,a1,a2");
    expect(names(moveTask(sample(), "a2", 1, 1))[1]).toBe("a:a1,a2,a3");
  });

  it("level = number of levels makes a new lowest level", () => {
    const d = moveTask(sample(), "a2", 4);
    expect(names(d)).toEqual(["limits:vel,acc", "a:a1,a3", "b:b1", "c:c1,c2", "level4:a2"]);
  });

  it("a relaxable level left empty disappears", () => {
    const d = moveTask(sample(), "b1", 1, 0);
    expect(names(d)).toEqual(["limits:vel,acc", "a:b1,a1,a2,a3", "c:c1,c2"]);
  });

  it("moving the lone task of a level into a new level keeps the count", () => {
    const d = moveTask(sample(), "b1", 4);
    expect(names(d)).toEqual(["limits:vel,acc", "a:a1,a2,a3", "c:c1,c2", "level4:b1"]);
  });

  it("the hard level stays even when emptied", () => {
    let d = moveTask(sample(), "vel", 1);
    d = moveTask(d, "acc", 1);
    expect(d.levels[0]).toEqual({ name: "limits", tasks: [] });
    expect(d.levels).toHaveLength(4);
  });

  it("rejects unknown tasks, levels and indices, naming the field", () => {
    expect(() => moveTask(sample(), "nope", 1)).toThrow(/name: no task 'nope'/);
    expect(() => moveTask(sample(), "a1", 5)).toThrow(/level: must be between 0 and 4/);
    expect(() => moveTask(sample(), "a1", -1)).toThrow(StackEditError);
    expect(() => moveTask(sample(), "a1", 2, 2)).toThrow(/index: must be between 0 and 1/);
    try {
      moveTask(sample(), "nope", 1);
    } catch (e) {
      expect((e as StackEditError).status).toBe(404);
    }
  });

  it("does not change its input", () => {
    const s = sample();
    moveTask(s, "a1", 4);
    expect(s).toEqual(sample());
  });

  it("names a new level like the server, skipping names in use", () => {
    expect(newLevelName(sample().levels)).toBe("level4");
    const used = [...sample().levels, { name: "level5", tasks: [] }, { name: "level6", tasks: [] }];
    expect(newLevelName(used)).toBe("level7");
    expect(newLevelName([...sample().levels, { name: "level5", tasks: [] }])).toBe("level6");
  });
});

describe("moveLevel (POST /api/stack/levels/move)", () => {
  it("reorders relaxable levels", () => {
    expect(names(moveLevel(sample(), 3, 1))).toEqual(["limits:vel,acc", "c:c1,c2", "a:a1,a2,a3", "b:b1"]);
    expect(names(moveLevel(sample(), 1, 3))).toEqual(["limits:vel,acc", "b:b1", "c:c1,c2", "a:a1,a2,a3"]);
  });

  it("keeps the γ with its level", () => {
    const d = moveLevel(sample(), 1, 2);
    expect(d.levels[2]).toMatchObject({ name: "a", gamma: 100 });
  });

  it("level 0 cannot move and nothing moves onto it", () => {
    expect(() => moveLevel(sample(), 0, 1)).toThrow(/from: must be a relaxable level, 1 to 3/);
    expect(() => moveLevel(sample(), 1, 0)).toThrow(/to: must be a relaxable level/);
    expect(() => moveLevel(sample(), 1, 4)).toThrow(/to:/);
  });
});

describe("γ and enable edits", () => {
  it("sets and clears γ of a relaxable level", () => {
    expect(setGamma(sample(), 2, 1e3).levels[2].gamma).toBe(1000);
    expect(setGamma(sample(), 1, null).levels[1].gamma).toBeNull();
  });

  it("rejects γ on the hard level, γ ≤ 0, NaN and unknown levels", () => {
    expect(() => setGamma(sample(), 0, 10)).toThrow(/level 0 is the hard level/);
    expect(() => setGamma(sample(), 1, 0)).toThrow(/gamma: must be a finite number > 0/);
    expect(() => setGamma(sample(), 1, Number.NaN)).toThrow(/gamma/);
    expect(() => setGamma(sample(), 1, Infinity)).toThrow(/gamma/);
    expect(() => setGamma(sample(), 9, 1)).toThrow(/k: no level 9/);
  });

  it("switches tasks off and on", () => {
    const off = setEnabled(sample(), [], "b1", false);
    expect(off).toEqual(["b1"]);
    expect(setEnabled(sample(), ["a1", "b1"], "b1", true)).toEqual(["a1"]);
    expect(() => setEnabled(sample(), [], "zz", false)).toThrow(/no task/);
  });

  it("maps the log slider to γ and back", () => {
    expect(sliderToGamma(2)).toBe(100);
    expect(sliderToGamma(gammaToSlider(150))).toBe(150);
    expect(gammaToSlider(1e9)).toBe(6);
    expect(gammaToSlider(1e-9)).toBe(-2);
    expect(sliderToGamma(-1.5)).toBeCloseTo(0.0316, 6);
  });
});

describe("drag and keyboard helpers", () => {
  it("dropIndex: before a chip, counted after the task left", () => {
    const s = sample();
    expect(dropIndex(s, "a1", 1, "a3")).toBe(1); // a2 a3 → before a3
    expect(dropIndex(s, "a3", 1, "a1")).toBe(0);
    expect(dropIndex(s, "c1", 1, "a2")).toBe(1);
    expect(dropIndex(s, "c1", 1, null)).toBeNull();
    expect(dropIndex(s, "a2", 1, "a2")).toBe(1); // dropped on itself: stays
    expect(dropIndex(s, "c1", 4, null)).toBeNull(); // new level
    // applied, the index gives the expected order
    expect(names(moveTask(s, "a1", 1, dropIndex(s, "a1", 1, "a3")))[1]).toBe("a:a2,a1,a3");
  });

  it("stepMove: up and down a level, a new lowest level, the hard level locked", () => {
    const s = sample();
    expect(stepMove(s, "vel", 1)).toBeNull();
    expect(stepMove(s, "a1", -1)).toBeNull();
    expect(stepMove(s, "a1", 1)).toEqual({ task: "a1", level: 2, index: null });
    expect(stepMove(s, "b1", -1)).toEqual({ task: "b1", level: 1, index: null });
    expect(stepMove(s, "c1", 1)).toEqual({ task: "c1", level: 4, index: null });
    const b1down = stepMove(s, "b1", 1)!;
    // the emptied level disappears: b1 lands in c, now level 2
    expect(names(moveTask(s, b1down.task, b1down.level, b1down.index))).toEqual([
      "limits:vel,acc", "a:a1,a2,a3", "c:c1,c2,b1",
    ]);
    const lone = moveTask(s, "c1", 1);
    expect(stepMove(lone, "c2", 1)).toBeNull(); // alone in the lowest level
  });

  it("maps telemetry violations to levels by name and colours them", () => {
    const s = sample();
    const lv = ["a", "b", "c", "regularization"];
    expect(levelViolation(s, 2, lv, [0, 0.5, 1, 3])).toBe(0.5);
    expect(levelViolation(s, 0, lv, [0, 0.5, 1, 3])).toBeUndefined();
    expect(levelViolation(s, 1, undefined, undefined)).toBeUndefined();
    expect(levelViolation(moveLevel(s, 3, 1), 1, lv, [0, 0.5, 1, 3])).toBe(1);
    expect(violationClass(0)).toBe("ok");
    expect(violationClass(1e-9)).toBe("ok");
    expect(violationClass(1e-4)).toBe("warn");
    expect(violationClass(0.3)).toBe("bad");
    expect(violationClass(null)).toBe("bad");
    expect(violationClass(undefined)).toBe("unknown");
  });
});
