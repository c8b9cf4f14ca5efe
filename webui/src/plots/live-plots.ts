/** The live time-series plots, redrawn at 15 Hz from the telemetry buffer: violation per level,
 *  joints actuated and solve time for robot A (solid) and the ghost B (dashed), and A's joint
 *  velocities. Each keeps a sensible fixed-minimum scale (plots/scales.ts). */
import type uPlot from "uplot";
import type { TelemetryBuffer } from "../telemetry";
import { LOG_FLOOR } from "../telemetry";
import { A_COLOR, B_COLOR, B_DASH, levelColor, levelColorOf, OPTIMUM_COLOR } from "./colors";
import { countRange, logRange, maxAbsOf, maxOf, symmetricRange, zeroBasedRange, type Range } from "./scales";
import { TimePlot, type LegendItem, type SeriesSpec } from "./time-plot";

export interface RobotNames {
  a: string;
  /** null: the ghost is off */
  b: string | null;
}

type Kind = "violations" | "joints" | "solve" | "qdot";

/** The smallest y span of each plot: noise never fills a plot. */
export const MIN_SOLVE_US = 200;
export const MIN_QDOT = 0.1; // [rad/s]
export const VIOLATION_DECADES = 4;

export class LivePlots {
  private plots: Record<Kind, TimePlot>;
  private layout = "";
  private drawn = "";
  paused = false;

  constructor(
    private readonly buf: TelemetryBuffer,
    els: Record<Kind, HTMLElement>,
    private readonly names: () => RobotNames,
  ) {
    this.plots = {
      violations: new TimePlot(els.violations, "Violation per level (ℓ1, log)", true),
      joints: new TimePlot(els.joints, "Joints actuated (|q̇| > 0)"),
      solve: new TimePlot(els.solve, "Solve time [µs]"),
      qdot: new TimePlot(els.qdot, "Joint velocities q̇ (A) [rad/s]"),
    };
    const ro = new ResizeObserver(() => Object.values(this.plots).forEach((p) => p.resize()));
    Object.values(els).forEach((el) => ro.observe(el));
  }

  private withB(): boolean {
    return this.buf.ghostSeen || this.names().b !== null;
  }

  private build(): void {
    const b = this.buf;
    const B = this.withB();
    const ab = (label: string, color: string): SeriesSpec[] => [
      { label: `A ${label}`, stroke: color },
      ...(B ? [{ label: `B ${label}`, stroke: color, dash: B_DASH, width: 1.25 }] : []),
    ];
    this.plots.violations.build(b.levels.flatMap((n) => ab(n, levelColorOf(n))), this.data("violations"));
    this.plots.joints.build([...ab("joints", A_COLOR).map((s, i) => (i ? { ...s, stroke: B_COLOR } : s)), { label: "optimum", stroke: OPTIMUM_COLOR, dash: [2, 3], width: 1 }], this.data("joints"));
    this.plots.solve.build(ab("solve", A_COLOR).map((s, i) => (i ? { ...s, stroke: B_COLOR } : s)), this.data("solve"));
    this.plots.qdot.build(b.qdot.map((_, j) => ({ label: `q̇${j}`, stroke: levelColor(j), width: 1 })), this.data("qdot"));
  }

  private data(kind: Kind): uPlot.AlignedData {
    const b = this.buf;
    const B = this.withB();
    const pair = (a: (number | null)[], bb: (number | null)[]) => (B ? [a, bb] : [a]);
    switch (kind) {
      case "violations":
        return [b.t, ...b.a.violations.flatMap((col, i) => pair(col, b.b.violations[i]))] as uPlot.AlignedData;
      case "joints":
        return [b.t, ...pair(b.a.joints, b.b.joints), b.optimum] as uPlot.AlignedData;
      case "solve":
        return [b.t, ...pair(b.a.solveUs, b.b.solveUs)] as uPlot.AlignedData;
      case "qdot":
        return [b.t, ...b.qdot] as uPlot.AlignedData;
    }
  }

  private yRange(kind: Kind): Range {
    const b = this.buf;
    switch (kind) {
      case "violations":
        return logRange(maxOf([...b.a.violations, ...b.b.violations]), LOG_FLOOR, VIOLATION_DECADES);
      case "joints":
        return countRange(b.qdot.length || null, maxOf([b.a.joints, b.b.joints, b.optimum]));
      case "solve":
        return zeroBasedRange(maxOf([b.a.solveUs, b.b.solveUs]), MIN_SOLVE_US);
      case "qdot":
        return symmetricRange(maxAbsOf(b.qdot), MIN_QDOT);
    }
  }

  private legends(): void {
    const n = this.names();
    const B = this.withB();
    const ab: LegendItem[] = [
      { label: `A ${n.a}`, color: A_COLOR, style: "solid", title: "robot A: the main robot" },
      ...(B ? [{ label: `B ${n.b ?? "(off)"}`, color: B_COLOR, style: "dashed" as const, title: "robot B: the ghost" }] : []),
    ];
    const abGrey = ab.map((it) => ({ ...it, color: "#6b7280" }));
    this.plots.violations.setLegend([
      ...this.buf.levels.map((name) => ({ label: name, color: levelColorOf(name), style: "swatch" as const })),
      ...abGrey,
    ]);
    this.plots.joints.setLegend([...ab, { label: "optimum", color: OPTIMUM_COLOR, style: "dotted" }]);
    this.plots.solve.setLegend(ab);
    this.plots.qdot.setLegend([{ label: `${this.buf.qdot.length} joints`, color: "#6b7280", style: "swatch" }]);
  }

  draw(): void {
    if (this.paused) return;
    const b = this.buf;
    const layout = `${b.layout}:${this.withB()}`;
    const drawn = `${layout}:${b.t.length}:${b.lastT}:${this.names().a}:${this.names().b}`;
    if (drawn === this.drawn) return; // nothing new (paused): spare the CPU
    this.drawn = drawn;
    if (layout !== this.layout || !this.plots.violations.built) {
      this.layout = layout;
      this.build();
    }
    this.legends();
    const hi = b.lastT ?? 0;
    const x: Range = [Math.max(0, hi - b.window), Math.max(hi, b.window)];
    for (const kind of Object.keys(this.plots) as Kind[]) {
      const p = this.plots[kind];
      p.update(this.data(kind), x, this.yRange(kind));
      const el = p.el;
      el.dataset.points = String(b.t.length);
      el.dataset.lastT = b.lastT === null ? "" : b.lastT.toFixed(3);
      el.dataset.draws = String(Number(el.dataset.draws ?? 0) + 1);
      el.dataset.series = String(this.data(kind).length - 1);
    }
    const last = <T>(col: T[]) => (col.length ? col[col.length - 1] : null);
    const jd = this.plots.joints.el.dataset;
    jd.lastA = String(last(b.a.joints) ?? "");
    jd.lastB = String(last(b.b.joints) ?? "");
    const sd = this.plots.solve.el.dataset;
    sd.lastA = String(last(b.a.solveUs) ?? "");
    sd.lastB = String(last(b.b.solveUs) ?? "");
    const vd = this.plots.violations.el.dataset;
    vd.yRange = this.yRange("violations").map((v) => v.toExponential(0)).join(",");
  }
}
