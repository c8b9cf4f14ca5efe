import { describe, expect, it } from "vitest";
import { isTypingTarget, shortcutOf, SHORTCUTS } from "../src/shortcuts";

describe("keyboard shortcuts", () => {
  it("dispatch each key to its action", () => {
    expect(shortcutOf({ key: " " })).toBe("pause");
    expect(shortcutOf({ key: "s" })).toBe("step");
    expect(shortcutOf({ key: "S" })).toBe("step"); // caps lock
    expect(shortcutOf({ key: "r" })).toBe("reset");
    expect(shortcutOf({ key: "c" })).toBe("camera");
    expect(shortcutOf({ key: "z", ctrlKey: true })).toBe("undo");
    expect(shortcutOf({ key: "Z", ctrlKey: true, shiftKey: true })).toBe("redo");
    expect(shortcutOf({ key: "z", metaKey: true, shiftKey: true })).toBe("redo");
    expect(shortcutOf({ key: "y", ctrlKey: true })).toBe("redo");
    expect(shortcutOf({ key: "?", shiftKey: true })).toBe("help");
  });

  it("leave other keys and chords alone; a held key does not repeat a step", () => {
    expect(shortcutOf({ key: "x" })).toBeNull();
    expect(shortcutOf({ key: "s", ctrlKey: true })).toBeNull(); // the browser's save
    expect(shortcutOf({ key: "r", ctrlKey: true })).toBeNull(); // the browser's reload
    expect(shortcutOf({ key: "s", altKey: true })).toBeNull();
    expect(shortcutOf({ key: "s", repeat: true })).toBeNull();
    expect(shortcutOf({ key: "R", shiftKey: true })).toBeNull();
  });

  it("fire nothing while a field has the keyboard", () => {
    const el = (tagName: string, extra: Record<string, unknown> = {}) => ({ tagName, ...extra }) as unknown as Element;
    expect(isTypingTarget(el("INPUT", { type: "number" }))).toBe(true);
    expect(isTypingTarget(el("TEXTAREA"))).toBe(true);
    expect(isTypingTarget(el("SELECT"))).toBe(true);
    expect(isTypingTarget(el("DIV", { isContentEditable: true }))).toBe(true);
    expect(isTypingTarget(el("BUTTON"))).toBe(false);
    expect(isTypingTarget(null)).toBe(false);
  });

  it("every action is listed for the help panel", () => {
    expect(new Set(SHORTCUTS.map((s) => s.action))).toEqual(new Set(["pause", "step", "undo", "redo", "reset", "camera", "help"]));
  });
});
