/** The joint-activity strip: one row per joint (named as the server names them), |q̇| of
 *  robot A over the last seconds. White is a joint at rest (q̇ = 0 exactly): the sparsity of
 *  the answer, visible. */
import { h } from "../dom";
import type { TelemetryBuffer } from "../telemetry";
import { activityColor } from "./colors";
import { maxAbsOf, niceCeil } from "./scales";
import { parentSize, prepare } from "./canvas";

export const MIN_SCALE = 0.1; // [rad/s] full colour at no less than this
export const MAX_LABEL_PX = 96; // the joint names' column is at most this wide

/** The label of joint row `j`: its name, or j0, j1… before the server has named them. */
export function jointLabel(names: readonly string[], j: number): string {
  return names[j] ?? `j${j}`;
}

export class JointActivity {
  private readonly canvas: HTMLCanvasElement;
  private readonly scaleLabel: HTMLElement;

  constructor(
    private readonly el: HTMLElement,
    private readonly buf: TelemetryBuffer,
  ) {
    this.scaleLabel = h("span", { class: "legend" });
    this.canvas = h("canvas", { class: "strip" });
    const body = h("div", { class: "plot-body", title: "one row per joint, |q̇| of robot A over time; white: the joint is at rest (q̇ = 0)" }, this.canvas);
    el.replaceChildren(h("div", { class: "plot-head" }, h("span", { class: "plot-title" }, "Joint activity |q̇| (A)"), this.scaleLabel), body);
    new ResizeObserver(() => this.draw(true)).observe(body);
  }

  private drawn = "";

  /** Redraw when there is something new (or `force`: the card was resized). */
  draw(force = false): void {
    const b = this.buf;
    const { W, H } = parentSize(this.canvas);
    const key = `${b.layout}:${b.t.length}:${b.lastT}:${W}x${H}`;
    if (key === this.drawn && !force) return;
    this.drawn = key;
    const ctx = prepare(this.canvas, W, H);
    if (!ctx) return;
    const nq = b.qdot.length;
    const scale = niceCeil(Math.max(MIN_SCALE, maxAbsOf(b.qdot) ?? 0));
    const legend = `0 ▢ … ■ ${scale} rad/s`;
    if (this.scaleLabel.textContent !== legend) this.scaleLabel.textContent = legend;
    const bottom = 14;
    const plotH = H - bottom;
    const rowH = nq ? plotH / nq : plotH;
    const labelFont = `${Math.min(10, Math.max(7, rowH - 1))}px system-ui`;
    ctx.font = labelFont;
    let widest = 0;
    for (let j = 0; j < nq; j++) widest = Math.max(widest, ctx.measureText(jointLabel(b.jointNames, j)).width);
    const left = Math.min(MAX_LABEL_PX, Math.max(30, Math.ceil(widest) + 6));
    const plotW = W - left - 4;
    if (!nq || !b.t.length) {
      ctx.fillStyle = "#6b7280";
      ctx.font = "11px system-ui";
      ctx.fillText("no steps yet", left, plotH / 2);
      return;
    }
    const hi = b.lastT ?? 0;
    const x0 = Math.max(0, hi - b.window), x1 = Math.max(hi, b.window);
    const xOf = (t: number) => left + ((t - x0) / (x1 - x0)) * plotW;
    let moving = 0;
    for (let j = 0; j < nq; j++) {
      const col = b.qdot[j];
      for (let i = 0; i < b.t.length; i++) {
        const xa = xOf(b.t[i]);
        const xb = i + 1 < b.t.length ? xOf(b.t[i + 1]) : xa + 2;
        ctx.fillStyle = activityColor(col[i], scale);
        ctx.fillRect(xa, j * rowH, Math.max(1, xb - xa + 0.5), Math.max(1, rowH - (rowH > 4 ? 1 : 0)));
      }
      const v = col[col.length - 1];
      if (v !== null && Math.abs(v) > 1e-6) moving++;
    }
    ctx.fillStyle = "#374151";
    ctx.font = labelFont;
    ctx.textBaseline = "middle";
    const every = rowH < 7 ? 2 : 1;
    for (let j = 0; j < nq; j += every) ctx.fillText(jointLabel(b.jointNames, j), 2, j * rowH + rowH / 2, left - 4);
    ctx.textBaseline = "alphabetic";
    ctx.fillStyle = "#6b7280";
    ctx.fillText(`${x0.toFixed(0)} s`, left, H - 2);
    ctx.fillText(`${x1.toFixed(0)} s`, W - 30, H - 2);
    this.el.dataset.joints = String(nq);
    this.el.dataset.labels = Array.from({ length: nq }, (_, j) => jointLabel(b.jointNames, j)).join(" ");
    this.el.dataset.moving = String(moving);
    this.el.dataset.points = String(b.t.length);
    this.el.dataset.lastT = b.lastT === null ? "" : b.lastT.toFixed(3);
  }
}
