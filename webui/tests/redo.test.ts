import { describe, expect, it } from "vitest";
import type { StackDocument } from "../src/api";
import { History } from "../src/history";

const doc = (n: number): StackDocument => ({ name: `d${n}`, levels: [{ name: "limits", tasks: [] }] });

describe("History (redo)", () => {
  it("an undone edit can be redone, and undone again", () => {
    const h = new History();
    h.record("a", doc(1), doc(2));
    h.record("b", doc(2), doc(3));
    h.undone(doc(3)); // undo b: d2 in force, d3 to redo
    expect(h.peek()?.label).toBe("a");
    expect(h.peekRedo()).toEqual({ label: "b", before: doc(3) });
    h.redone(doc(2)); // redo b: d3 in force again
    expect(h.peekRedo()).toBeUndefined();
    expect(h.peek()).toEqual({ label: "b", before: doc(2) });
  });

  it("a new edit forgets what could be redone; clear forgets both", () => {
    const h = new History();
    h.record("a", doc(1), doc(2));
    h.undone(doc(2));
    expect(h.redoSize).toBe(1);
    h.record("c", doc(1), doc(4));
    expect(h.redoSize).toBe(0);
    h.undone(doc(4));
    let n = 0;
    h.onChange(() => n++);
    h.clear();
    expect([h.size, h.redoSize, n]).toEqual([0, 0, 1]);
  });
});
