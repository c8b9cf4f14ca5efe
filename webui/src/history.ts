/** Undo: the documents in force before this page's last edits. Undo re-PUTs the newest one
 *  (whole or nothing); it is dropped only when the server took it. */
import type { StackDocument } from "./api";

export interface Entry {
  /** what the edit did, e.g. "remove task foo" */
  label: string;
  /** the document in force before it */
  before: StackDocument;
}

export class History {
  private entries: Entry[] = [];
  private listeners: (() => void)[] = [];

  constructor(private readonly limit = 50) {}

  /** Record an edit that changed `before` into `after` (nothing when they are equal). */
  record(label: string, before: StackDocument, after: StackDocument): void {
    if (sameDocument(before, after)) return;
    this.entries.push({ label, before: structuredClone(before) });
    if (this.entries.length > this.limit) this.entries.shift();
    this.changed();
  }

  peek(): Entry | undefined {
    return this.entries.at(-1);
  }

  /** The newest entry is in force again: forget it. */
  drop(): void {
    this.entries.pop();
    this.changed();
  }

  clear(): void {
    if (!this.entries.length) return;
    this.entries = [];
    this.changed();
  }

  get size(): number {
    return this.entries.length;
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
