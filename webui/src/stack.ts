/**
 * Reading a stack document for the view, and forming edit requests. No edit rules live here:
 * the server applies every edit and its reply is what the page shows (while an edit is in
 * flight the page only marks what it touches as pending).
 *
 * Levels are numbered as in the document: 0 is the hard level, 1… relaxable, highest first.
 */
import type { ConflictRow, StackDocument, TaskSpec } from "./api";

/** [level index, task index] of `name`, or null. */
export function findTask(doc: StackDocument, name: string): [number, number] | null {
  for (let li = 0; li < doc.levels.length; li++) {
    const ti = (doc.levels[li].tasks ?? []).findIndex((t) => t.name === name);
    if (ti >= 0) return [li, ti];
  }
  return null;
}

export function taskSpec(doc: StackDocument, name: string): TaskSpec | null {
  const at = findTask(doc, name);
  return at ? doc.levels[at[0]].tasks![at[1]] : null;
}

export function tasksOf(doc: StackDocument, k: number): TaskSpec[] {
  return doc.levels[k]?.tasks ?? [];
}

export function allTasks(doc: StackDocument): TaskSpec[] {
  return doc.levels.flatMap((l) => l.tasks ?? []);
}

/**
 * The `index` of POST /api/stack/move for dropping `task` before the chip `before` (null: at
 * the end) of `level`. The API counts it after the task has left its own level.
 */
export function dropIndex(doc: StackDocument, task: string, level: number, before: string | null): number | null {
  if (before === task) {
    const at = findTask(doc, task);
    return at && at[0] === level ? at[1] : null;
  }
  if (before === null || level >= doc.levels.length) return null;
  const names = tasksOf(doc, level).map((t) => t.name).filter((n) => n !== task);
  const at = names.indexOf(before);
  return at < 0 ? null : at;
}

/**
 * The target level of the ▲ (-1) / ▼ (+1) buttons: one level up or down; ▼ from the lowest
 * level is level = number of levels, which the API reads as "a new lowest level". null: ▲ is
 * off in level 1 (into the hard level only by a deliberate drag) and in the hard level.
 */
export function stepLevel(doc: StackDocument, task: string, dir: -1 | 1): number | null {
  const at = findTask(doc, task);
  if (!at || at[0] === 0) return null;
  const [li] = at;
  if (dir < 0) return li > 1 ? li - 1 : null;
  return li + 1;
}

/** Telemetry names the relaxable levels: the violation of level k (1…) by its name. */
export function levelViolation(
  doc: StackDocument,
  k: number,
  names: readonly string[] | undefined,
  violations: readonly (number | null)[] | undefined,
): number | null | undefined {
  if (!names || !violations || k < 1 || k >= doc.levels.length) return undefined;
  const i = names.indexOf(doc.levels[k].name);
  return i >= 0 ? violations[i] : undefined;
}

export type ViolationClass = "ok" | "warn" | "bad" | "unknown";

/** Green at (numerically) 0, amber when small, red otherwise. */
export function violationClass(v: number | null | undefined, tol = 1e-6, warn = 1e-2): ViolationClass {
  if (v === undefined) return "unknown";
  if (v === null || !Number.isFinite(v)) return "bad";
  if (v <= tol) return "ok";
  return v <= warn ? "warn" : "bad";
}

/** The rows of each task in a conflict, e.g. velocity_limits → [8]. */
export function conflictByTask(rows: readonly ConflictRow[]): Map<string, number[]> {
  const out = new Map<string, number[]>();
  for (const r of rows) out.set(r.task, [...(out.get(r.task) ?? []), r.row]);
  return out;
}

/** What row `row` of a task stands for, when the page can tell: joint limit tasks have one
 *  row per joint (their `joints`, or every joint in robot order: `robotJoints`, the names the
 *  telemetry gives, or j0, j1… before it has). */
export function rowMeaning(spec: TaskSpec | null, row: number, robotJoints?: readonly string[]): string | null {
  if (!spec || !/^joint_(velocity|acceleration|position)_limit$/.test(spec.type)) return null;
  const joints = (spec as { joints?: string[] | null }).joints;
  return joints ? (joints[row] ?? null) : (robotJoints?.[row] ?? `j${row}`);
}

/** `base`, or `base_2`, `base_3`… — the first name no task of `doc` has. */
export function uniqueTaskName(doc: StackDocument | null, base: string): string {
  const used = new Set(doc ? allTasks(doc).map((t) => t.name) : []);
  if (!used.has(base)) return base;
  let k = 2;
  while (used.has(`${base}_${k}`)) k++;
  return `${base}_${k}`;
}

/** Log slider position ↔ γ. */
export const GAMMA_LOG_MIN = -2;
export const GAMMA_LOG_MAX = 6;
export function gammaToSlider(g: number): number {
  return Math.min(GAMMA_LOG_MAX, Math.max(GAMMA_LOG_MIN, Math.log10(g)));
}
export function sliderToGamma(s: number): number {
  const g = 10 ** s;
  const p = 10 ** (Math.floor(Math.log10(g)) - 2); // 3 significant digits
  return Math.round(g / p) * p;
}
