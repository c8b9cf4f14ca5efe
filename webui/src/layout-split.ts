/** The resizable split between the 3D scene and the plots: a handle between the two rows of the
 *  left column; dragging it (or the arrow keys on it) sets the scene's share of their height,
 *  kept in localStorage. The share is two `fr` values on the column (`--scene-fr`,
 *  `--plots-fr`), so the grid still sizes everything else. */

export const SPLIT_KEY = "taskstack.sceneShare";
// the scene's share of the scene + plots height: at 1280×800 a plot keeps room for a legend
// of three lines (the ghost on)
export const DEFAULT_SHARE = 0.52;
export const MIN_SHARE = 0.25;
export const MAX_SHARE = 0.85;
const KEY_STEP = 0.05;

/** `share` clamped to what keeps both the scene and the plots usable; NaN → the default. */
export function clampShare(share: number): number {
  if (!Number.isFinite(share)) return DEFAULT_SHARE;
  return Math.min(MAX_SHARE, Math.max(MIN_SHARE, share));
}

/** The stored share, else the default (storage may be off). */
export function storedShare(storage: Pick<Storage, "getItem"> | null = safeStorage()): number {
  const raw = storage?.getItem(SPLIT_KEY);
  return raw === null || raw === undefined ? DEFAULT_SHARE : clampShare(Number(raw));
}

function safeStorage(): Storage | null {
  try {
    return window.localStorage;
  } catch {
    return null; // storage disabled: the split still works, unremembered
  }
}

export class LayoutSplit {
  share: number;

  /** `column`: the grid whose rows are scene, handle, plots; `scene`, `plots`: its rows. */
  constructor(
    private readonly column: HTMLElement,
    private readonly handle: HTMLElement,
    private readonly scene: HTMLElement,
    private readonly plots: HTMLElement,
  ) {
    this.share = storedShare();
    this.apply();
    handle.addEventListener("pointerdown", (e) => this.start(e));
    handle.addEventListener("keydown", (e) => {
      const step = e.key === "ArrowUp" ? -KEY_STEP : e.key === "ArrowDown" ? KEY_STEP : 0;
      if (!step) return;
      e.preventDefault();
      this.set(this.share + step);
    });
  }

  /** Set the scene's share (clamped) and remember it. */
  set(share: number): void {
    this.share = clampShare(share);
    this.apply();
    try {
      window.localStorage.setItem(SPLIT_KEY, String(Math.round(this.share * 1000) / 1000));
    } catch {
      /* storage off: not remembered */
    }
  }

  private apply(): void {
    this.column.style.setProperty("--scene-fr", `${this.share}fr`);
    this.column.style.setProperty("--plots-fr", `${1 - this.share}fr`);
    this.handle.setAttribute("aria-valuenow", String(Math.round(this.share * 100)));
  }

  private start(e: PointerEvent): void {
    if (e.button !== 0) return;
    e.preventDefault();
    const top = this.scene.getBoundingClientRect().top;
    const bottom = this.plots.getBoundingClientRect().bottom;
    const free = bottom - top - this.handle.getBoundingClientRect().height;
    if (free <= 0) return;
    this.handle.setPointerCapture(e.pointerId);
    document.body.classList.add("split-active"); // the iframe must not swallow the moves
    const move = (ev: PointerEvent) => this.set((ev.clientY - top) / free);
    const end = () => {
      document.body.classList.remove("split-active");
      this.handle.removeEventListener("pointermove", move);
      this.handle.removeEventListener("pointerup", end);
      this.handle.removeEventListener("pointercancel", end);
    };
    this.handle.addEventListener("pointermove", move);
    this.handle.addEventListener("pointerup", end);
    this.handle.addEventListener("pointercancel", end);
  }
}
