/** Undo and redo: the documents in force before this page's last edits. Undo re-PUTs the
 *  newest one (whole or nothing) and keeps the document it replaced for redo; each is moved
 *  only when the server took it. A new edit forgets what could be redone. */
import type { StackDocument } from "./api";

export interface Entry {
  /** what the edit did, e.g. "remove task foo" */
  label: string;
  /** the document in force before it */
  before: StackDocument;
}

export class History {
  private entries: Entry[] = [];
  /** undone edits, newest last: `before` is the document to put back (the one undo replaced) */
  private redoable: Entry[] = [];
  private listeners: (() => void)[] = [];

  constructor(private readonly limit = 50) {}

  /** Record an edit that changed `before` into `after` (nothing when they are equal). */
  record(label: string, before: StackDocument, after: StackDocument): void {
    if (sameDocument(before, after)) return;
    this.push(label, before);
    this.redoable = [];
    this.changed();
  }

  peek(): Entry | undefined {
    return this.entries.at(-1);
  }

  /** The newest entry is in force again: forget it (nothing to redo). */
  drop(): void {
    this.entries.pop();
    this.changed();
  }

  /** The newest entry was undone, replacing `current`: it moves to the redo list. */
  undone(current: StackDocument): void {
    const e = this.entries.pop();
    if (e) this.redoable.push({ label: e.label, before: structuredClone(current) });
    this.changed();
  }

  /** What redo would put back (the newest undone edit). */
  peekRedo(): Entry | undefined {
    return this.redoable.at(-1);
  }

  /** The newest undone edit is in force again, replacing `current`: undoable again. */
  redone(current: StackDocument): void {
    const e = this.redoable.pop();
    if (e) this.push(e.label, current);
    this.changed();
  }

  clear(): void {
    if (!this.entries.length && !this.redoable.length) return;
    this.entries = [];
    this.redoable = [];
    this.changed();
  }

  get size(): number {
    return this.entries.length;
  }

  get redoSize(): number {
    return this.redoable.length;
  }

  private push(label: string, before: StackDocument): void {
    this.entries.push({ label, before: structuredClone(before) });
    if (this.entries.length > this.limit) this.entries.shift();
  }

  onChange(fn: () => void): void {
    this.listeners.push(fn);
  }

  private changed(): void {
    for (const fn of this.listeners) fn();
  }
}

/** Equal as JSON values, whatever the key order. */
export function sameDocument(a: unknown, b: unknown): boolean {
  return canonical(a) === canonical(b);
}

export function canonical(v: unknown): string {
  return JSON.stringify(v, (_k, x: unknown) =>
    x && typeof x === "object" && !Array.isArray(x)
      ? Object.fromEntries(Object.entries(x as Record<string, unknown>).sort(([p], [q]) => (p < q ? -1 : p > q ? 1 : 0)))
      : x,
  );
}
