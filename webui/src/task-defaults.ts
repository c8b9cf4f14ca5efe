/** Starting values of a new task's form: the fields of a task of the same type already in the
 *  stack (frames and the like that compile on this robot), else the schema's defaults. */
import type { StackDocument } from "./api";
import { allTasks } from "./stack";
import { FIXED_FIELDS, type JsonSchema } from "./schema-form";

export function newTaskDefaults(type: string, schema: JsonSchema, doc: StackDocument | null): Record<string, unknown> {
  const out: Record<string, unknown> = {};
  for (const [k, s] of Object.entries(schema.properties ?? {})) {
    if (!FIXED_FIELDS.has(k) && s.default !== undefined) out[k] = s.default;
  }
  const same = doc ? allTasks(doc).find((t) => t.type === type) : undefined;
  if (same) {
    for (const [k, v] of Object.entries(same)) if (!FIXED_FIELDS.has(k)) out[k] = structuredClone(v);
    return out;
  }
  for (const k of schema.required ?? []) {
    if (FIXED_FIELDS.has(k) || k in out) continue;
    const pick = suggestions(doc, k)[0];
    if (pick !== undefined) out[k] = pick;
  }
  return out;
}

/** Distinct text values of field `key` in the stack's tasks (e.g. frame: left_tool, right_tool), most used first. */
export function suggestions(doc: StackDocument | null, key: string): string[] {
  if (!doc) return [];
  // a frame field also offers the frames other frame fields name
  const same = (k: string) => k === key || (/^frame/.test(key) && /^frame/.test(k));
  const count = new Map<string, number>();
  for (const t of allTasks(doc))
    for (const [k, v] of Object.entries(t)) if (same(k) && typeof v === "string") count.set(v, (count.get(v) ?? 0) + 1);
  // the most used first: the likeliest to be wanted
  return [...count].sort(([a, m], [b, n]) => n - m || (a < b ? -1 : 1)).map(([v]) => v);
}
