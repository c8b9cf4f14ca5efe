/** A stack as a file: export to JSON or YAML, import either (a bare document, a GET /api/stack
 *  reply, or a preset file with a `stack:`). What is imported is PUT whole; the server checks it. */
import { parse, stringify } from "yaml";
import type { StackDocument } from "./api";

export type Format = "json" | "yaml";

export function exportStack(doc: StackDocument, format: Format): string {
  return format === "json" ? JSON.stringify(doc, null, 2) + "\n" : stringify(doc, { lineWidth: 0 });
}

export class ImportError extends Error {}

export function importStack(text: string): StackDocument {
  if (!text.trim()) throw new ImportError("nothing to import: paste a stack or choose a file");
  let data: unknown;
  try {
    data = /^\s*[{[]/.test(text) ? JSON.parse(text) : parse(text);
  } catch (err) {
    throw new ImportError(`not JSON or YAML: ${(err as Error).message.split("\n")[0]}`);
  }
  const obj = data as Record<string, unknown> | null;
  const doc = obj && typeof obj === "object" && !Array.isArray(obj)
    ? ("levels" in obj ? obj : (obj.document ?? obj.stack ?? null))
    : null;
  if (!doc || typeof doc !== "object" || !Array.isArray((doc as { levels?: unknown }).levels))
    throw new ImportError("no stack in it: a stack document has `levels` (a list, the hard level first)");
  return doc as StackDocument;
}
