/** Colours shared by every view: level k has the same colour in the violation plot, the LP
 *  sparsity pattern and the stack's level cards. */
/** Level colours: distinct from each other and from B's orange. */
export const PALETTE = ["#2563eb", "#dc2626", "#16a34a", "#7c3aed", "#0891b2", "#db2777", "#ca8a04",
  "#0d9488", "#4338ca", "#65a30d", "#92400e", "#be123c", "#0284c7", "#a21caf", "#475569"];

export const HARD_COLOR = "#374151";
export const A_COLOR = "#2563eb";
export const B_COLOR = "#ea580c";
export const OPTIMUM_COLOR = "#111827";
/** B (the ghost) is drawn dashed in the colour A would have */
export const B_DASH = [5, 3];

/** The i-th colour of the palette (joints, series without a level). */
export function levelColor(i: number): string {
  return PALETTE[((i % PALETTE.length) + PALETTE.length) % PALETTE.length];
}

const byName = new Map<string, number>();

/** The colour of a level, by its name: given when first seen and kept, so that a level keeps
 *  its colour when priorities change (the stack, the plots and the LP pattern agree). */
export function levelColorOf(name: string): string {
  let i = byName.get(name);
  if (i === undefined) {
    i = byName.size;
    byName.set(name, i);
  }
  return levelColor(i);
}

/** |q̇| / scale → a fill colour: white exactly at 0 (a joint at rest: the sparsity shows),
 *  a visible tint for any motion, dark blue at full scale. */
export function activityColor(v: number | null, scale: number, eps = 1e-6): string {
  if (v === null || !Number.isFinite(v)) return "#f3f4f6";
  const a = Math.abs(v);
  if (a <= eps) return "#ffffff";
  const f = Math.min(1, 0.18 + 0.82 * (a / Math.max(scale, eps)));
  // white → #1e3a8a
  const mix = (c0: number, c1: number) => Math.round(c0 + (c1 - c0) * f);
  return `rgb(${mix(255, 30)}, ${mix(255, 58)}, ${mix(255, 138)})`;
}
