/** Axis ranges that stay readable: a minimum span (no autoscale onto 1e-13 noise), a log floor
 *  for violations, integer joint counts. Pure functions of the data's extremes. */

export type Range = [number, number];

/** The largest finite value of some columns (null when there is none). */
export function maxOf(cols: readonly (readonly (number | null)[])[]): number | null {
  let hi: number | null = null;
  for (const c of cols) for (const v of c) if (v !== null && Number.isFinite(v) && (hi === null || v > hi)) hi = v;
  return hi;
}

/** The largest |value| of some columns (null when there is none). */
export function maxAbsOf(cols: readonly (readonly (number | null)[])[]): number | null {
  let hi: number | null = null;
  for (const c of cols)
    for (const v of c) if (v !== null && Number.isFinite(v) && (hi === null || Math.abs(v) > hi)) hi = Math.abs(v);
  return hi;
}

/** 1, 2, 5 × 10^k at or above `v` (v > 0). */
export function niceCeil(v: number): number {
  if (!(v > 0) || !Number.isFinite(v)) return 1;
  const e = 10 ** Math.floor(Math.log10(v));
  for (const m of [1, 2, 5, 10]) if (m * e >= v * (1 - 1e-12)) return m * e;
  return 10 * e;
}

/** [0, top] with top ≥ minTop, a little above the data. */
export function zeroBasedRange(hi: number | null, minTop: number): Range {
  const top = hi === null ? minTop : Math.max(minTop, hi * 1.1);
  return [0, niceCeil(top)];
}

/** [−m, m] with m ≥ minHalf. */
export function symmetricRange(maxAbs: number | null, minHalf: number): Range {
  const m = niceCeil(Math.max(minHalf, (maxAbs ?? 0) * 1.1));
  return [-m, m];
}

/** A log axis from `floor` to a decade above the data, spanning at least `minDecades`. */
export function logRange(hi: number | null, floor: number, minDecades = 3): Range {
  const lo = Math.round(Math.log10(floor));
  const top = hi === null || hi <= floor ? lo + minDecades : Math.max(lo + minDecades, Math.ceil(Math.log10(hi) + 0.05));
  return [floor, Number(`1e${Math.round(top)}`)]; // exact powers of ten (10 ** -4 is not)
}

/** Joint counts: 0 … the number of joints, whole numbers. */
export function countRange(n: number | null, hi: number | null): Range {
  const top = Math.max(n ?? 0, hi ?? 0, 1);
  return [0, top + 0.5];
}

/** An axis label: short, no float noise. */
export function tick(v: number | null): string {
  if (v === null) return "";
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a < 1e-2 || a >= 1e5) return v.toExponential(0).replace("e+", "e");
  return String(Number(v.toPrecision(3)));
}

/** The labels of one axis: as short as `tick` makes them, but with the digits it takes for
 *  every label to read its own value — so that no two labels repeat at any t (1025 stays
 *  "1025", not 1.02e3 → "1020"). */
export function tickLabels(vals: readonly (number | null)[]): string[] {
  const nums = vals.filter((v): v is number => v !== null && Number.isFinite(v));
  const step = nums.slice(1).reduce((m, v, i) => Math.min(m, Math.abs(v - nums[i])), Infinity);
  const scale = Number.isFinite(step) && step > 0 ? step : Math.max(...nums.map(Math.abs), 1e-300);
  const exact = (f: (v: number) => string) => nums.every((v) => Math.abs(Number(f(v)) - v) <= scale * 1e-6);
  if (exact(tick)) return vals.map(tick);
  const plain = nums.every((v) => v === 0 || (Math.abs(v) >= 1e-2 && Math.abs(v) < 1e5));
  const label = (d: number) => (v: number) =>
    v === 0 ? "0" : plain ? trimZeros(v.toFixed(d)) : v.toExponential(d).replace("e+", "e");
  let d = 0;
  while (d < 15 && !exact(label(d))) d++;
  const f = label(d);
  return vals.map((v) => (v === null ? "" : Number.isFinite(v) ? f(v) : String(v)));
}

function trimZeros(s: string): string {
  return s.includes(".") ? s.replace(/\.?0+$/, "") : s;
}

/** Decade ticks of a log axis, thinned to one every k decades so labels stay `minGap` px apart. */
export function logSplits(min: number, max: number, heightPx: number, minGap = 16): number[] {
  const lo = Math.ceil(Math.log10(min) - 1e-9);
  const hi = Math.floor(Math.log10(max) + 1e-9);
  const n = hi - lo;
  if (n < 0) return [];
  const fit = Math.max(1, Math.floor(heightPx / minGap));
  const step = Math.max(1, Math.ceil(n / fit));
  const out: number[] = [];
  for (let e = lo; e <= hi; e += step) out.push(Number(`1e${e}`));
  return out;
}
