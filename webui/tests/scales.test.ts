import { describe, expect, it } from "vitest";
import { countRange, logRange, logSplits, maxAbsOf, maxOf, niceCeil, symmetricRange, tick, zeroBasedRange } from "../src/plots/scales";

describe("plot scales", () => {
  it("never autoscale onto numerical noise: a minimum span", () => {
    expect(zeroBasedRange(1e-13, 200)).toEqual([0, 200]);
    expect(zeroBasedRange(null, 200)).toEqual([0, 200]);
    expect(zeroBasedRange(900, 200)).toEqual([0, 1000]);
    expect(symmetricRange(1e-13, 0.1)).toEqual([-0.1, 0.1]);
    expect(symmetricRange(0.7, 0.1)).toEqual([-1, 1]);
  });

  it("log axes start at the floor and span at least some decades", () => {
    expect(logRange(1e-13, 1e-8, 4)).toEqual([1e-8, 1e-4]);
    expect(logRange(null, 1e-8, 4)).toEqual([1e-8, 1e-4]);
    const [lo, hi] = logRange(2.8, 1e-8, 4);
    expect(lo).toBe(1e-8);
    expect(hi).toBeCloseTo(10);
  });

  it("log ticks: decades, thinned to fit the height", () => {
    expect(logSplits(1e-8, 10, 400)).toEqual([1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1, 10]);
    expect(logSplits(1e-8, 10, 64)).toEqual([1e-8, 1e-5, 1e-2, 10]);
    expect(logSplits(1e-8, 1e-4, 10)).toEqual([1e-8, 1e-4]);
  });

  it("joint counts from 0 to the number of joints", () => {
    expect(countRange(15, 9)).toEqual([0, 15.5]);
    expect(countRange(null, null)).toEqual([0, 1.5]);
  });

  it("extremes skip nulls and non-finite values", () => {
    expect(maxOf([[1, null, 3], [2, Number.NaN]])).toBe(3);
    expect(maxOf([[null]])).toBeNull();
    expect(maxAbsOf([[-4, 2], [null]])).toBe(4);
  });

  it("niceCeil and tick labels", () => {
    expect(niceCeil(0.7)).toBe(1);
    expect(niceCeil(130)).toBe(200);
    expect(niceCeil(500)).toBe(500);
    expect(tick(0)).toBe("0");
    expect(tick(1e-8)).toBe("1e-8");
    expect(tick(0.30000000000000004)).toBe("0.3");
  });
});
