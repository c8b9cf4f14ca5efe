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

/** Where the level colours are kept between page loads (a Storage, or nothing). */
export interface ColorStore {
  getItem(key: string): string | null;
  setItem(key: string, value: string): void;
}

const STORE_KEY = "taskstack.level-colors";

/** A palette index per level name: a new name starts at its name's hash (the same on every page
 *  and after every reload), moved to a free index when another level of the same stack has it;
 *  kept (in the store, when there is one) so that a level keeps its colour by name. */
export class LevelColors {
  private readonly byName: Map<string, number>;

  constructor(private readonly store: ColorStore | null) {
    this.byName = new Map(Object.entries(readStore(store)));
  }

  /** The palette index of `name`. */
  index(name: string): number {
    return this.byName.get(name) ?? hashIndex(name);
  }

  /** Give the levels of one stack distinct colours, keeping those they already have. */
  assign(names: readonly string[]): void {
    const taken = new Set<number>();
    let changed = false;
    const fresh: string[] = [];
    for (const n of names) {
      const i = this.byName.get(n);
      if (i !== undefined && !taken.has(i)) taken.add(i);
      else fresh.push(n);
    }
    for (const n of fresh) {
      let i = hashIndex(n);
      for (let k = 0; k < PALETTE.length && taken.has(i); k++) i = (i + 1) % PALETTE.length;
      taken.add(i);
      if (this.byName.get(n) !== i) {
        this.byName.set(n, i);
        changed = true;
      }
    }
    if (changed && this.store) {
      try {
        this.store.setItem(STORE_KEY, JSON.stringify(Object.fromEntries(this.byName)));
      } catch {
        /* a full or denied store: the colours still hold for this page */
      }
    }
  }
}

function readStore(store: ColorStore | null): Record<string, number> {
  try {
    const raw = JSON.parse(store?.getItem(STORE_KEY) ?? "{}") as unknown;
    if (!raw || typeof raw !== "object") return {};
    return Object.fromEntries(
      Object.entries(raw as Record<string, unknown>).filter(
        (e): e is [string, number] => Number.isInteger(e[1]) && (e[1] as number) >= 0 && (e[1] as number) < PALETTE.length,
      ),
    );
  } catch {
    return {};
  }
}

/** FNV-1a of the name → a palette index. */
export function hashIndex(name: string): number {
  let h = 0x811c9dc5;
  for (let i = 0; i < name.length; i++) h = Math.imul(h ^ name.charCodeAt(i), 0x01000193);
  return (h >>> 0) % PALETTE.length;
}

const browserStore = (): ColorStore | null => {
  try {
    return typeof localStorage === "undefined" ? null : localStorage;
  } catch {
    return null;
  }
};

/** The page's level colours. */
export const levelColors = new LevelColors(browserStore());

/** The colour of a level, by its name: the same in the stack, the plots and the LP pattern,
 *  when priorities change and after a reload. */
export function levelColorOf(name: string): string {
  return levelColor(levelColors.index(name));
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
