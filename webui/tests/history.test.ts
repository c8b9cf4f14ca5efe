import { describe, expect, it } from "vitest";
import type { StackDocument } from "../src/api";
import { canonical, History, sameDocument } from "../src/history";

const doc = (n: number): StackDocument => ({ name: `d${n}`, levels: [{ name: "limits", tasks: [] }] });

describe("History (undo)", () => {
  it("records the document before each edit that changed something, newest first", () => {
    const h = new History();
    h.record("a", doc(1), doc(2));
    h.record("no-op", doc(2), doc(2));
    h.record("b", doc(2), doc(3));
    expect(h.size).toBe(2);
    expect(h.peek()).toEqual({ label: "b", before: doc(2) });
    h.drop();
    expect(h.peek()?.label).toBe("a");
  });

  it("keeps a copy (later changes of the document do not leak in) and a bounded length", () => {
    const h = new History(2);
    const d = doc(1);
    h.record("a", d, doc(2));
    d.name = "changed";
    expect(h.peek()?.before.name).toBe("d1");
    h.record("b", doc(2), doc(3));
    h.record("c", doc(3), doc(4));
    expect(h.size).toBe(2);
  });

  it("tells listeners, and compares documents whatever the key order", () => {
    const h = new History();
    let n = 0;
    h.onChange(() => n++);
    h.record("a", doc(1), doc(2));
    h.clear();
    h.clear();
    expect(n).toBe(2);
    expect(sameDocument({ a: 1, b: [1, { c: 2, d: 3 }] }, { b: [1, { d: 3, c: 2 }], a: 1 })).toBe(true);
    expect(sameDocument({ a: [1, 2] }, { a: [2, 1] })).toBe(false);
    expect(canonical({ b: 1, a: 2 })).toBe('{"a":2,"b":1}');
  });
});
