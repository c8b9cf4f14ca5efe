import { describe, expect, it } from "vitest";
import type { StackDocument } from "../src/api";
import type { JsonSchema } from "../src/schema-form";
import { newTaskDefaults, suggestions } from "../src/task-defaults";

const schema: JsonSchema = {
  properties: {
    name: { type: "string" }, enabled: { type: "boolean", default: true }, type: { const: "frame_position" },
    frame: { type: "string" }, target: { type: "array" }, gain: { type: "number", default: 1 },
  },
  required: ["name", "type", "frame", "target"],
};

const doc = {
  name: "s",
  levels: [
    { name: "limits", tasks: [] },
    { name: "safety", tasks: [{ name: "clear", type: "collision_avoidance", frame_a: "left_tool", frame_b: "right_tool", d_min: 0.3 }] },
  ],
} as unknown as StackDocument;

describe("a new task's starting values", () => {
  it("schema defaults, and frames the stack already names", () => {
    expect(newTaskDefaults("frame_position", schema, doc)).toEqual({ gain: 1, frame: "left_tool" });
    expect(suggestions(doc, "frame")).toEqual(["left_tool", "right_tool"]);
    expect(suggestions(null, "frame")).toEqual([]);
  });

  it("offers the most used frames first", () => {
    const d = { name: "s", levels: [{ name: "l", tasks: [
      { name: "a", type: "frame_position", frame: "right_tool" },
      { name: "b", type: "collision_avoidance", frame_a: "left_tool", frame_b: "right_tool" },
      { name: "c", type: "progress_rate", progress: "s" },
    ] }] } as unknown as StackDocument;
    expect(suggestions(d, "frame")).toEqual(["right_tool", "left_tool"]);
    expect(suggestions(d, "progress")).toEqual(["s"]);
  });

  it("copies a task of the same type when the stack has one (not its name)", () => {
    const withReach = {
      ...doc,
      levels: [...doc.levels, { name: "reach", tasks: [{ name: "left_reach", enabled: false, type: "frame_position", frame: "left_tool", target: [0.3, -0.24, 0.4], gain: 2 }] }],
    } as unknown as StackDocument;
    expect(newTaskDefaults("frame_position", schema, withReach)).toEqual({ gain: 2, frame: "left_tool", target: [0.3, -0.24, 0.4] });
  });
});
