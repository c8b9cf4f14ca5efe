/** The sparsity pattern of the LP solved in the last step (GET /api/lp, polled a few times a
 *  second): one dot per non-zero, rows coloured by level, active rows (violated or at a
 *  bound) marked at the left, the x columns apart from the slack columns. */
import { api, type LPPattern, type Robot } from "../api";
import { h } from "../dom";
import { HARD_COLOR, levelColorOf } from "./colors";
import { parentSize, prepare } from "./canvas";

export interface LpSummary {
  rows: number;
  cols: number;
  nnz: number;
  active: number;
  violated: number;
}

export function summarize(lp: LPPattern): LpSummary {
  const violated = lp.row_state.filter((s) => s === "violated").length;
  const tight = lp.row_state.filter((s) => s === "tight").length;
  return { rows: lp.rows, cols: lp.cols, nnz: lp.nnz, active: violated + tight, violated };
}

/** The colour index of a row: its level (sum rows of level k as level k), −1 for hard rows. */
export function rowLevel(lp: LPPattern, r: number): number {
  const k = lp.row_level[r];
  const p = lp.levels.length;
  return k >= p ? k - p : k;
}

export class LpSparsity {
  private readonly canvas: HTMLCanvasElement;
  private readonly info: HTMLElement;
  private readonly which: HTMLButtonElement;
  private robot: Robot = "main";
  private lp: LPPattern | null = null;
  private timer: number | undefined;
  private inFlight = false;

  constructor(
    private readonly el: HTMLElement,
    private readonly ghostOn: () => boolean,
    private readonly hz = 3,
  ) {
    this.info = h("span", { class: "legend" });
    this.which = h("button", { type: "button", class: "mini", "data-testid": "lp-robot", title: "show the LP of robot A or of the ghost B" }, "A");
    this.which.addEventListener("click", () => {
      this.robot = this.robot === "main" ? "ghost" : "main";
      this.which.textContent = this.robot === "main" ? "A" : "B";
      void this.poll();
    });
    this.canvas = h("canvas", { class: "strip" });
    const body = h("div", { class: "plot-body", title: "one dot per non-zero, rows coloured by level (sum rows lighter); left: rows at a bound (dark) or violated (red); the grey line separates x from the slacks" }, this.canvas);
    el.replaceChildren(h("div", { class: "plot-head" }, h("span", { class: "plot-title" }, "LP sparsity (this step)"), this.which, this.info), body);
    new ResizeObserver(() => this.draw()).observe(body); // polled a few times a second: follow the card now
  }

  start(): void {
    this.timer = window.setInterval(() => void this.poll(), 1000 / this.hz);
  }

  stop(): void {
    window.clearInterval(this.timer);
  }

  private async poll(): Promise<void> {
    if (this.inFlight || document.hidden) return;
    if (this.robot === "ghost" && !this.ghostOn()) {
      this.robot = "main";
      this.which.textContent = "A";
    }
    this.which.hidden = !this.ghostOn();
    this.inFlight = true;
    try {
      this.lp = await api.lp(this.robot);
      this.draw();
    } catch {
      /* the server is down or busy: keep the last picture */
    } finally {
      this.inFlight = false;
    }
  }

  draw(): void {
    const { W, H } = parentSize(this.canvas);
    const ctx = prepare(this.canvas, W, H);
    if (!ctx) return;
    const lp = this.lp;
    if (!lp) {
      this.info.textContent = "";
      ctx.fillStyle = "#6b7280";
      ctx.font = "11px system-ui";
      ctx.fillText("no LP (before the first step, or a method without one)", 8, H / 2);
      this.el.dataset.nnz = "";
      return;
    }
    const sum = summarize(lp);
    const text = `${sum.rows}×${sum.cols} · nnz ${sum.nnz} · ${sum.active} active (${sum.violated} violated)`;
    if (this.info.textContent !== text) this.info.textContent = text;
    const mark = 8, gap = 3;
    const cw = (W - mark - gap - 2) / Math.max(1, lp.cols);
    const rh = (H - 2) / Math.max(1, lp.rows);
    const x0 = mark + gap;
    const colorOf = (r: number) => {
      const k = rowLevel(lp, r);
      return k < 0 ? HARD_COLOR : levelColorOf(lp.levels[k]);
    };
    // row bands: light level colour, active rows marked at the left
    for (let r = 0; r < lp.rows; r++) {
      const y = 1 + r * rh;
      ctx.globalAlpha = 0.08;
      ctx.fillStyle = colorOf(r);
      ctx.fillRect(x0, y, W - x0 - 2, Math.max(1, rh));
      ctx.globalAlpha = 1;
      const st = lp.row_state[r];
      if (st !== "free") {
        ctx.fillStyle = st === "violated" ? "#dc2626" : "#111827";
        ctx.fillRect(0, y, mark, Math.max(1, rh - (rh > 3 ? 0.5 : 0)));
      }
    }
    // x | slacks
    ctx.fillStyle = "#9ca3af";
    ctx.fillRect(x0 + lp.x_cols * cw, 0, 1, H);
    const sz = Math.max(1.5, Math.min(cw, rh) * 0.9);
    for (const [r, c] of lp.entries) {
      ctx.globalAlpha = lp.row_level[r] >= lp.levels.length ? 0.5 : 1; // sum rows lighter
      ctx.fillStyle = colorOf(r);
      ctx.fillRect(x0 + c * cw + (cw - sz) / 2, 1 + r * rh + (rh - sz) / 2, sz, sz);
    }
    ctx.globalAlpha = 1;
    const d = this.el.dataset;
    d.rows = String(sum.rows);
    d.cols = String(sum.cols);
    d.nnz = String(sum.nnz);
    d.active = String(sum.active);
    d.robot = this.robot;
  }
}
