import { describe, expect, it } from "vitest";
import type { LPPattern } from "../src/api";
import { rowLevel, summarize } from "../src/plots/lp-sparsity";

const lp: LPPattern = {
  rows: 5, cols: 6, x_cols: 2, nnz: 4, levels: ["a", "b"],
  row_level: [-1, 0, 1, 2, 3], row_state: ["tight", "violated", "free", "free", "tight"],
  entries: [[0, 0], [1, 1], [2, 0], [3, 4]],
};

describe("LP sparsity", () => {
  it("counts active rows (violated or at a bound) and colours sum rows as their level", () => {
    expect(summarize(lp)).toEqual({ rows: 5, cols: 6, nnz: 4, active: 3, violated: 1 });
    expect([0, 1, 2, 3, 4].map((r) => rowLevel(lp, r))).toEqual([-1, 0, 1, 0, 1]);
  });
});
