import { describe, expect, it } from "vitest";
import { tick, tickLabels } from "../src/plots/scales";

const distinct = (xs: string[]) => new Set(xs).size === xs.length;

describe("tick labels", () => {
  it("never repeat once t ≥ 1000 s (1025 was shown as 1020 by 3 significant digits)", () => {
    const vals = [1015, 1020, 1025, 1030, 1035];
    expect(vals.map(tick)).toContain("1020"); // the bug: 1025 → "1.02e3" → "1020" next to 1020
    expect(tickLabels(vals)).toEqual(["1015", "1020", "1025", "1030", "1035"]);
  });

  it("read their own value, at any t and any spacing", () => {
    for (const t0 of [0, 3.5, 999.5, 1000, 12345.5, 99999, 123456, 1e6 + 0.5])
      for (const step of [0.1, 0.2, 0.5, 1, 2, 5, 10]) {
        const k0 = Math.round(t0 / step);
        const vals = Array.from({ length: 6 }, (_, i) => (k0 + i) * step); // as uPlot makes them: float noise included
        const labels = tickLabels(vals);
        expect(distinct(labels), `${t0} step ${step}: ${labels.join(" ")}`).toBe(true);
        labels.forEach((l, i) => expect(Math.abs(Number(l) - vals[i])).toBeLessThan(step * 1e-3));
      }
  });

  it("stay short where they can: the same labels as before for small values and decades", () => {
    expect(tickLabels([0, 0.5, 1, 1.5])).toEqual(["0", "0.5", "1", "1.5"]);
    expect(tickLabels([1e-8, 1e-6, 1e-4])).toEqual(["1e-8", "1e-6", "1e-4"]);
    expect(tickLabels([null, 2, 4])).toEqual(["", "2", "4"]);
  });
});
