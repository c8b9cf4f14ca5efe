/** Numbers as what they mean: a few significant digits and their unit, never float noise
 *  (`1.04719755119659` is shown `1.05 rad/s²`, its exact value kept in a tooltip). */

/** `v` to `digits` significant digits (whole numbers of 4+ digits stay whole), no "e+" below
 *  1e6, no trailing zeros. */
export function sig(v: number, digits = 3): string {
  if (!Number.isFinite(v)) return String(v);
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-4) return v.toExponential(digits - 1).replace("e+", "e").replace(/\.?0+e/, "e");
  if (a >= 10 ** digits) return String(Math.round(v));
  return String(Number(v.toPrecision(digits)));
}

/** `v` with its unit, e.g. `quantity(1.0471975, "rad/s²")` → `1.05 rad/s²`. */
export function quantity(v: number, unit: string, digits = 3): string {
  return unit ? `${sig(v, digits)} ${unit}` : sig(v, digits);
}

const DEG = 180 / Math.PI;

/** An angular quantity [rad, rad/s, rad/s²] with its value in degrees:
 *  `angular(1.0471975, "rad/s²")` → `1.05 rad/s² (60.0 °/s²)`. */
export function angular(v: number, unit: string): string {
  const deg = unit.replace(/^rad/, "°");
  return `${quantity(v, unit)} (${(v * DEG).toFixed(1)} ${deg})`;
}
