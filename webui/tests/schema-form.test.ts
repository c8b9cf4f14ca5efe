import { describe, expect, it } from "vitest";
import { changedValues, formatValue, formFields, parseForm, parseValue, type Field, type JsonSchema } from "../src/schema-form";

// GET /api/task-types, as the server sends it (frame_position and joint_velocity_limit)
const framePosition: JsonSchema = {
  additionalProperties: false,
  properties: {
    name: { maxLength: 200, minLength: 1, title: "Name", type: "string" },
    enabled: { default: true, title: "Enabled", type: "boolean" },
    type: { const: "frame_position", title: "Type", type: "string" },
    frame: { title: "Frame", type: "string" },
    target: { maxItems: 3, minItems: 3, prefixItems: [{ type: "number" }, { type: "number" }, { type: "number" }], title: "Target", type: "array" },
    gain: { default: 1.0, minimum: 0.0, title: "Gain", type: "number" },
    axes: { default: ["x", "y", "z"], items: { enum: ["x", "y", "z"], type: "string" }, title: "Axes", type: "array" },
  },
  required: ["name", "type", "frame", "target"],
} as JsonSchema;

const velocityLimit: JsonSchema = {
  properties: {
    name: { type: "string" },
    joints: { anyOf: [{ items: { type: "string" }, type: "array" }, { type: "null" }], default: null, title: "Joints" },
    type: { const: "joint_velocity_limit", type: "string" },
    limit: { anyOf: [{ minimum: 0, type: "number" }, { items: { minimum: 0, type: "number" }, type: "array" }, { type: "null" }], default: null, title: "Limit" },
    reference: { default: "world", enum: ["world", "local"], title: "Reference", type: "string" },
    period: { anyOf: [{ exclusiveMinimum: 0, type: "number" }, { type: "null" }], default: null, title: "Period" },
  },
  required: ["name", "type"],
};

const byKey = (fs: Field[]) => Object.fromEntries(fs.map((f) => [f.key, f]));

describe("a form from a task type's JSON schema", () => {
  it("leaves out name, type and enabled, and picks an input per field", () => {
    const f = byKey(formFields(framePosition));
    expect(Object.keys(f)).toEqual(["frame", "target", "gain", "axes"]);
    expect(f.frame.kind).toEqual({ kind: "text" });
    expect(f.frame.required).toBe(true);
    expect(f.target.kind).toEqual({ kind: "vector", length: 3 });
    expect(f.gain).toMatchObject({ kind: { kind: "number" }, required: false, default: 1 });
    expect(f.axes.kind).toEqual({ kind: "choices", values: ["x", "y", "z"] });
  });

  it("anyOf with null is nullable; a number or one per joint", () => {
    const f = byKey(formFields(velocityLimit));
    expect(f.joints).toMatchObject({ kind: { kind: "strings" }, nullable: true });
    expect(f.limit).toMatchObject({ kind: { kind: "number-or-numbers" }, nullable: true });
    expect(f.reference.kind).toEqual({ kind: "enum", values: ["world", "local"] });
    expect(f.period).toMatchObject({ kind: { kind: "number" }, nullable: true });
  });

  it("parses what was typed; empty means null, the default or 'required'", () => {
    const f = byKey([...formFields(framePosition), ...formFields(velocityLimit)]);
    expect(parseValue(f.target, ["0.3", "-0.2", "0.5"])).toEqual({ ok: true, value: [0.3, -0.2, 0.5] });
    expect(parseValue(f.target, ["0.3", "x", "0.5"]).ok).toBe(false);
    expect(parseValue(f.gain, "2.5")).toEqual({ ok: true, value: 2.5 });
    expect(parseValue(f.gain, "fast")).toEqual({ ok: false, error: "Gain: not a number: 'fast'" });
    expect(parseValue(f.gain, "")).toEqual({ ok: true, value: 1, omit: true });
    expect(parseValue(f.frame, "")).toEqual({ ok: false, error: "Frame: required" });
    expect(parseValue(f.limit, "")).toEqual({ ok: true, value: null });
    expect(parseValue(f.limit, "0.5")).toEqual({ ok: true, value: 0.5 });
    expect(parseValue(f.limit, "0.5, 1")).toEqual({ ok: true, value: [0.5, 1] });
    expect(parseValue(f.limit, "[0.5]")).toEqual({ ok: false, error: "Limit: numbers, got '[0.5]'" });
    expect(parseValue(f.joints, "j1, j2 j3")).toEqual({ ok: true, value: ["j1", "j2", "j3"] });
    expect(parseValue(f.axes, ["x", "z"])).toEqual({ ok: true, value: ["x", "z"] });
  });

  it("formats a value back into its input", () => {
    const f = byKey([...formFields(framePosition), ...formFields(velocityLimit)]);
    expect(formatValue(f.target, [0.3, -0.24, 0.4])).toEqual(["0.3", "-0.24", "0.4"]);
    expect(formatValue(f.target, undefined)).toEqual(["", "", ""]);
    expect(formatValue(f.limit, [1, 2])).toBe("1, 2");
    expect(formatValue(f.limit, null)).toBe("");
    expect(formatValue(f.axes, ["x", "y"])).toEqual(["x", "y"]);
    for (const [k, v] of [["target", [1, 2, 3]], ["limit", 0.8], ["joints", ["a", "b"]], ["gain", 2]] as const) {
      const p = parseValue(f[k], formatValue(f[k], v));
      expect(p).toEqual({ ok: true, value: v });
    }
  });

  it("a whole form: values, every error, and what changed against the document", () => {
    const fields = formFields(framePosition);
    const ok = parseForm(fields, { frame: "left_tool", target: ["0.3", "0", "0.4"], gain: "", axes: ["x", "y", "z"] });
    expect(ok).toEqual({ values: { frame: "left_tool", target: [0.3, 0, 0.4], axes: ["x", "y", "z"] }, errors: [] });
    const bad = parseForm(fields, { frame: "", target: ["a", "", ""], gain: "g" });
    expect(bad.errors).toHaveLength(3);
    const spec = { name: "r", type: "frame_position", frame: "left_tool", target: [0.3, 0, 0.4], gain: 1, axes: ["x", "y", "z"] };
    expect(changedValues({ frame: "left_tool", target: [0.3, 0, 0.5], gain: 1 }, spec)).toEqual({ target: [0.3, 0, 0.5] });
  });
});
