/**
 * The task-stack model of the page, mirroring the server's edit semantics (server/live.py):
 *
 * - `levels[0]` is the hard level; levels 1… are relaxable, highest priority first.
 * - moveTask(task, level, index): the task leaves its level, then is inserted at `index` of
 *   `level` (index counted after it left; null = at the end); `level === levels.length` makes
 *   a new lowest level; a relaxable level left empty disappears (level 0 always stays).
 * - moveLevel(from, to): reorder relaxable levels (both in 1 … levels.length − 1).
 *
 * Every function is pure: it returns a new document or throws a StackEditError naming the field,
 * like the server's 422/404. The page uses them to compute requests and to preview an edit
 * until the server's reply (the authority) arrives.
 */

export interface TaskSpec {
  name: string;
  type: string;
  [field: string]: unknown;
}

export interface LevelSpec {
  name: string;
  gamma?: number | null;
  tasks: TaskSpec[];
}

export interface StackDocument {
  name?: string;
  robot?: string | null;
  variables?: string[] | null;
  solver?: Record<string, unknown>;
  levels: LevelSpec[];
}

/** GET /api/stack */
export interface StackView {
  version: number;
  document: StackDocument;
  disabled: string[];
}

export class StackEditError extends Error {
  constructor(
    public field: string,
    message: string,
    public status = 422,
  ) {
    super(`${field}: ${message}`);
  }
}

function clone(doc: StackDocument): StackDocument {
  return structuredClone(doc);
}

/** [level index, task index] of `name`. */
export function findTask(doc: StackDocument, name: string): [number, number] {
  for (let li = 0; li < doc.levels.length; li++) {
    const ti = doc.levels[li].tasks.findIndex((t) => t.name === name);
    if (ti >= 0) return [li, ti];
  }
  throw new StackEditError("name", `no task '${name}' in the stack`, 404);
}

/** A level name not yet used (the server names new levels `level<k>`). */
export function newLevelName(levels: LevelSpec[]): string {
  const names = new Set(levels.map((l) => l.name));
  let k = levels.length;
  while (names.has(`level${k}`)) k++;
  return `level${k}`;
}

export function moveTask(
  doc: StackDocument,
  task: string,
  level: number,
  index: number | null = null,
): StackDocument {
  const out = clone(doc);
  const levels = out.levels;
  const [li, ti] = findTask(out, task);
  if (!Number.isInteger(level) || level < 0 || level > levels.length)
    throw new StackEditError("level", `must be between 0 and ${levels.length}, got ${level}`);
  const [spec] = levels[li].tasks.splice(ti, 1);
  if (level === levels.length) levels.push({ name: newLevelName(levels), tasks: [] });
  const target = levels[level].tasks;
  const at = index === null ? target.length : index;
  if (!Number.isInteger(at) || at < 0 || at > target.length)
    throw new StackEditError("index", `must be between 0 and ${target.length}, got ${at}`);
  target.splice(at, 0, spec);
  out.levels = levels.filter((lv, k) => k === 0 || lv.tasks.length > 0);
  return out;
}

export function moveLevel(doc: StackDocument, from: number, to: number): StackDocument {
  const out = clone(doc);
  const n = out.levels.length;
  for (const [field, k] of [
    ["from", from],
    ["to", to],
  ] as const) {
    if (!Number.isInteger(k) || k < 1 || k >= n)
      throw new StackEditError(field, `must be a relaxable level, 1 to ${n - 1}, got ${k}`);
  }
  const [lv] = out.levels.splice(from, 1);
  out.levels.splice(to, 0, lv);
  return out;
}

export function setGamma(doc: StackDocument, k: number, gamma: number | null): StackDocument {
  if (!Number.isInteger(k) || k < 0 || k >= doc.levels.length)
    throw new StackEditError("k", `no level ${k}; levels 0 to ${doc.levels.length - 1}`, 404);
  if (k === 0 && gamma !== null)
    throw new StackEditError("gamma", "level 0 is the hard level: it has no γ");
  if (gamma !== null && !(Number.isFinite(gamma) && gamma > 0))
    throw new StackEditError("gamma", `must be a finite number > 0, got ${gamma}`);
  const out = clone(doc);
  out.levels[k].gamma = gamma;
  return out;
}

/** The disabled set after switching `task` on or off. */
export function setEnabled(
  doc: StackDocument,
  disabled: readonly string[],
  task: string,
  enabled: boolean,
): string[] {
  findTask(doc, task);
  const set = new Set(disabled);
  if (enabled) set.delete(task);
  else set.add(task);
  return [...set].sort();
}

/**
 * The `index` of POST /api/stack/move for dropping `task` before the chip `before` (null = at
 * the end) of level `level`: counted after the task has left its own level.
 */
export function dropIndex(
  doc: StackDocument,
  task: string,
  level: number,
  before: string | null,
): number | null {
  if (before === null || before === task) {
    if (before === task) {
      const [li, ti] = findTask(doc, task);
      return li === level ? ti : null;
    }
    return null;
  }
  if (level >= doc.levels.length) return null;
  const names = doc.levels[level].tasks.map((t) => t.name).filter((n) => n !== task);
  const at = names.indexOf(before);
  return at < 0 ? null : at;
}

/** Keyboard alternative: the move request that takes `task` one level up (-1) or down (+1). */
export function stepMove(
  doc: StackDocument,
  task: string,
  dir: -1 | 1,
): { task: string; level: number; index: number | null } | null {
  const [li] = findTask(doc, task);
  if (li === 0) return null; // the hard level is locked
  const alone = doc.levels[li].tasks.length === 1;
  if (dir < 0) {
    if (li === 1) return null; // already in the highest relaxable level
    return { task, level: li - 1, index: null };
  }
  const last = doc.levels.length - 1;
  if (li === last) {
    if (alone) return null; // a lone task in the lowest level cannot go lower
    return { task, level: doc.levels.length, index: null }; // a new lowest level
  }
  // moving the lone task of level li down: li disappears, the target shifts up by one
  return { task, level: li + 1, index: null };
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
