import { describe, expect, it } from "vitest";
import { hashIndex, LevelColors, type ColorStore } from "../src/plots/colors";

/** A Storage stand-in: what a reload of the page would read back. */
function memoryStore(): ColorStore & { data: Map<string, string> } {
  const data = new Map<string, string>();
  return { data, getItem: (k) => data.get(k) ?? null, setItem: (k, v) => void data.set(k, v) };
}

describe("level colours by name", () => {
  it("a level keeps its colour across reloads, whatever the order the levels come in", () => {
    const store = memoryStore();
    const first = new LevelColors(store);
    first.assign(["paths", "left_progress", "right_progress"]);
    const before = ["paths", "left_progress", "right_progress"].map((n) => first.index(n));
    const reloaded = new LevelColors(store); // a new page: the module state is gone
    reloaded.assign(["right_progress", "paths", "left_progress"]); // priorities changed
    expect(["paths", "left_progress", "right_progress"].map((n) => reloaded.index(n))).toEqual(before);
  });

  it("the levels of one stack get distinct colours, even when their names hash alike", () => {
    const names = Array.from({ length: 40 }, (_, i) => `level${i}`);
    const clash = names.filter((n) => hashIndex(n) === hashIndex(names[0])).slice(0, 3);
    expect(clash.length).toBeGreaterThan(1);
    const c = new LevelColors(null);
    c.assign(clash);
    expect(new Set(clash.map((n) => c.index(n))).size).toBe(clash.length);
  });

  it("without a store, a new name's colour is its hash: the same on every page", () => {
    expect(new LevelColors(null).index("S1")).toBe(new LevelColors(null).index("S1"));
    const bad = memoryStore();
    bad.data.set("taskstack.level-colors", "{not json");
    expect(new LevelColors(bad).index("S1")).toBe(hashIndex("S1"));
  });
});
