import { describe, expect, it } from "vitest";
import { DEFAULT_SHARE, MAX_SHARE, MIN_SHARE, SPLIT_KEY, clampShare, storedShare } from "../src/layout-split";

const storage = (v: string | null) => ({ getItem: (k: string) => (k === SPLIT_KEY ? v : null) });

describe("the scene / plots split", () => {
  it("clamps a share to what keeps both rows usable, NaN to the default", () => {
    expect(clampShare(0.01)).toBe(MIN_SHARE);
    expect(clampShare(0.99)).toBe(MAX_SHARE);
    expect(clampShare(0.5)).toBe(0.5);
    expect(clampShare(Number.NaN)).toBe(DEFAULT_SHARE);
  });

  it("reads the remembered share, clamped; nothing or garbage stored gives the default", () => {
    expect(storedShare(storage("0.7"))).toBe(0.7);
    expect(storedShare(storage("5"))).toBe(MAX_SHARE);
    expect(storedShare(storage("tall"))).toBe(DEFAULT_SHARE);
    expect(storedShare(storage(null))).toBe(DEFAULT_SHARE);
    expect(storedShare(null)).toBe(DEFAULT_SHARE);
  });
});
