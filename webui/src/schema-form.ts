/**
 * A form from a task type's JSON schema (GET /api/task-types: pydantic's schema of its fields):
 * which input each field gets, and the text ↔ value conversions. Only the shape is read here;
 * the values are checked by the server, whose message the page shows.
 */

export interface JsonSchema {
  type?: string | string[];
  enum?: unknown[];
  const?: unknown;
  anyOf?: JsonSchema[];
  items?: JsonSchema;
  prefixItems?: JsonSchema[];
  minItems?: number;
  maxItems?: number;
  minimum?: number;
  exclusiveMinimum?: number;
  default?: unknown;
  title?: string;
  description?: string;
  properties?: Record<string, JsonSchema>;
  required?: string[];
}

export type FieldKind =
  | { kind: "number" }
  | { kind: "text" }
  | { kind: "enum"; values: string[] }
  | { kind: "boolean" }
  /** a fixed number of numbers, e.g. a position [m] */
  | { kind: "vector"; length: number }
  /** any number of numbers, e.g. one target per axis */
  | { kind: "numbers" }
  /** a subset of fixed values, e.g. axes */
  | { kind: "choices"; values: string[] }
  /** any number of names, e.g. joints */
  | { kind: "strings" }
  /** one number for all, or one each */
  | { kind: "number-or-numbers" }
  /** anything else, as JSON */
  | { kind: "json" };

export interface Field {
  key: string;
  title: string;
  kind: FieldKind;
  required: boolean;
  /** null is a value ("use the robot's default" and the like): an empty input means null */
  nullable: boolean;
  default?: unknown;
}

/** What an input holds: text, a checkbox, or the parts of a vector / choice group. */
export type Raw = string | boolean | string[];

export type Parsed = { ok: true; value: unknown; omit?: boolean } | { ok: false; error: string };

/** Fields the form never shows: the name (its own input), the type (the form's), enabled (the chip's switch). */
export const FIXED_FIELDS = new Set(["name", "type", "enabled"]);

const isType = (s: JsonSchema, t: string) => s.type === t || (Array.isArray(s.type) && s.type.includes(t));

function kindOf(s: JsonSchema): FieldKind {
  if (Array.isArray(s.enum) && s.enum.every((v) => typeof v === "string")) return { kind: "enum", values: s.enum as string[] };
  if (isType(s, "number") || isType(s, "integer")) return { kind: "number" };
  if (isType(s, "boolean")) return { kind: "boolean" };
  if (isType(s, "string")) return { kind: "text" };
  if (isType(s, "array")) {
    const items = s.prefixItems;
    if (items && items.length && items.every((i) => isType(i, "number") || isType(i, "integer")))
      return { kind: "vector", length: items.length };
    const it = s.items;
    if (it && Array.isArray(it.enum) && it.enum.every((v) => typeof v === "string")) return { kind: "choices", values: it.enum as string[] };
    if (it && (isType(it, "number") || isType(it, "integer"))) return { kind: "numbers" };
    if (it && isType(it, "string")) return { kind: "strings" };
  }
  return { kind: "json" };
}

/** The field of one property; `anyOf` with null is a nullable field of the other option. */
export function fieldOf(key: string, s: JsonSchema, required: boolean): Field {
  let nullable = false;
  let kind: FieldKind;
  if (s.anyOf) {
    const opts = s.anyOf.filter((o) => !isType(o, "null"));
    nullable = opts.length < s.anyOf.length;
    if (opts.length === 1) kind = kindOf(opts[0]);
    else {
      const kinds = opts.map(kindOf).map((k) => k.kind);
      kind = kinds.length === 2 && kinds.includes("number") && kinds.includes("numbers") ? { kind: "number-or-numbers" } : { kind: "json" };
    }
  } else kind = kindOf(s);
  return { key, title: s.title ?? key, kind, required, nullable, default: s.default };
}

/** The form of a task type: every property but the fixed ones, in the schema's order. */
export function formFields(schema: JsonSchema): Field[] {
  const req = new Set(schema.required ?? []);
  return Object.entries(schema.properties ?? {})
    .filter(([k, s]) => !FIXED_FIELDS.has(k) && s.const === undefined)
    .map(([k, s]) => fieldOf(k, s, req.has(k)));
}

const num = (t: string): number | null => {
  const v = Number(t.trim());
  return t.trim() !== "" && Number.isFinite(v) ? v : null;
};
const tokens = (t: string) => t.split(/[\s,;]+/).filter((x) => x !== "");

/** The value of an input; `omit` when the field is left to its default (a new task). */
export function parseValue(f: Field, raw: Raw): Parsed {
  const empty = raw === "" || (Array.isArray(raw) && f.kind.kind === "vector" && raw.every((x) => x.trim() === ""));
  if (empty) {
    if (f.nullable) return { ok: true, value: null };
    if (!f.required) return { ok: true, value: f.default, omit: true };
    return { ok: false, error: `${f.title}: required` };
  }
  switch (f.kind.kind) {
    case "boolean":
      return { ok: true, value: Boolean(raw) };
    case "text":
    case "enum":
      return { ok: true, value: String(raw) };
    case "number": {
      const v = num(String(raw));
      return v === null ? { ok: false, error: `${f.title}: not a number: '${raw}'` } : { ok: true, value: v };
    }
    case "vector": {
      const parts = Array.isArray(raw) ? raw : tokens(String(raw));
      const vs = parts.map(num);
      if (vs.length !== f.kind.length || vs.some((v) => v === null))
        return { ok: false, error: `${f.title}: ${f.kind.length} numbers, got '${parts.join(", ")}'` };
      return { ok: true, value: vs };
    }
    case "numbers":
    case "number-or-numbers": {
      const parts = tokens(String(raw));
      const vs = parts.map(num);
      if (vs.some((v) => v === null)) return { ok: false, error: `${f.title}: numbers, got '${raw}'` };
      if (f.kind.kind === "number-or-numbers" && vs.length === 1 && !/[,;[]/.test(String(raw))) return { ok: true, value: vs[0] };
      return { ok: true, value: vs };
    }
    case "choices":
      return { ok: true, value: Array.isArray(raw) ? raw : tokens(String(raw)) };
    case "strings":
      return { ok: true, value: tokens(String(raw)) };
    case "json":
      try {
        return { ok: true, value: JSON.parse(String(raw)) };
      } catch {
        return { ok: false, error: `${f.title}: not JSON: '${raw}'` };
      }
  }
}

/** What the input of `f` shows for `value`. */
export function formatValue(f: Field, value: unknown): Raw {
  const k = f.kind.kind;
  if (k === "boolean") return Boolean(value ?? f.default);
  if (value === null || value === undefined) {
    if (k === "vector") return Array.from({ length: (f.kind as { length: number }).length }, () => "");
    if (k === "choices") return [];
    return "";
  }
  switch (k) {
    case "vector":
      return (value as unknown[]).map((v) => String(v));
    case "choices":
      return Array.isArray(value) ? value.map(String) : tokens(String(value));
    case "numbers":
    case "strings":
    case "number-or-numbers":
      return Array.isArray(value) ? value.map(String).join(", ") : String(value);
    case "json":
      return JSON.stringify(value);
    default:
      return String(value);
  }
}

/** Parse a whole form: the values, or every field's error. */
export function parseForm(fields: Field[], raws: Record<string, Raw>): { values: Record<string, unknown>; errors: string[] } {
  const values: Record<string, unknown> = {};
  const errors: string[] = [];
  for (const f of fields) {
    const p = parseValue(f, raws[f.key] ?? "");
    if (!p.ok) errors.push(p.error);
    else if (!p.omit) values[f.key] = p.value;
  }
  return { values, errors };
}

/** The fields whose value differs from the document's (what a PATCH sends). */
export function changedValues(values: Record<string, unknown>, spec: Record<string, unknown>): Record<string, unknown> {
  return Object.fromEntries(Object.entries(values).filter(([k, v]) => JSON.stringify(v) !== JSON.stringify(spec[k] ?? null)));
}
