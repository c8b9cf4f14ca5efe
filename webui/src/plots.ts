/** The four live plots (uPlot), redrawn at ≥ 10 Hz from a TelemetryBuffer. */
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import type { TelemetryBuffer } from "./telemetry";

const PALETTE = ["#2563eb", "#dc2626", "#16a34a", "#d97706", "#7c3aed", "#0891b2", "#db2777",
  "#65a30d", "#ea580c", "#4f46e5", "#059669", "#b91c1c", "#0d9488", "#a16207", "#9333ea"];

type Kind = "violations" | "sparsity" | "solve-time" | "joint-velocities";

interface Spec {
  kind: Kind;
  title: string;
  el: HTMLElement;
}

function tick(v: number | null): string {
  if (v === null) return "";
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a < 1e-2 || a >= 1e5) return v.toExponential(0).replace("e+", "e");
  return String(Number(v.toPrecision(3)));
}

export class Plots {
  private plots = new Map<Kind, uPlot>();
  private layout = -1;
  private timer: number | undefined;
  paused = false;

  constructor(
    private buf: TelemetryBuffer,
    private specs: Spec[],
    private hz = 15,
  ) {
    const ro = new ResizeObserver(() => this.resize());
    for (const s of specs) ro.observe(s.el);
  }

  start(): void {
    this.timer = window.setInterval(() => this.draw(), 1000 / this.hz);
  }

  reset(): void {
    this.buf.clear();
    this.draw();
  }

  private size(el: HTMLElement): { width: number; height: number } {
    const r = el.getBoundingClientRect();
    return { width: Math.max(160, Math.floor(r.width) - 4), height: Math.max(80, Math.floor(r.height) - 48) };
  }

  private resize(): void {
    for (const s of this.specs) {
      const p = this.plots.get(s.kind);
      if (!p) continue;
      const r = s.el.getBoundingClientRect();
      const title = (p.root.querySelector(".u-title") as HTMLElement | null)?.offsetHeight ?? 0;
      const legend = (p.root.querySelector(".u-legend") as HTMLElement | null)?.offsetHeight ?? 0;
      const width = Math.max(160, Math.floor(r.width) - 6);
      const height = Math.max(60, Math.floor(r.height) - title - legend - 8);
      if (width !== p.width || height !== p.height) p.setSize({ width, height });
    }
  }

  private build(): void {
    for (const p of this.plots.values()) p.destroy();
    this.plots.clear();
    const b = this.buf;
    const common = (el: HTMLElement, title: string): Partial<uPlot.Options> => ({
      title,
      ...this.size(el),
      legend: { show: true, live: false },
      cursor: { show: false },
      scales: { x: { time: false } },
      axes: [{ size: 30 }, { size: 58, values: (_u: uPlot, vals: number[]) => vals.map(tick) }],
    });
    for (const s of this.specs) {
      let series: uPlot.Series[] = [{ label: "t [s]" }];
      let opts: Partial<uPlot.Options> = {};
      if (s.kind === "violations") {
        series.push(...b.levels.map((n, i) => ({ label: n, stroke: PALETTE[i % PALETTE.length], width: 1.5 })));
        opts = { scales: { x: { time: false }, y: { distr: 3, log: 10 } } };
      } else if (s.kind === "sparsity") {
        series.push(
          { label: "joints actuated", stroke: PALETTE[0], width: 1.5 },
          { label: "optimum", stroke: "#111", dash: [6, 4], width: 1 },
        );
        opts = { scales: { x: { time: false }, y: { range: (_u, _lo, hi) => [0, Math.max(hi ?? 1, 1) + 1] } } };
      } else if (s.kind === "solve-time") {
        series.push({ label: "solver time [µs]", stroke: PALETTE[3], width: 1.5 });
        opts = { scales: { x: { time: false }, y: { range: (_u, _lo, hi) => [0, Math.max(hi ?? 1, 1) * 1.1] } } };
      } else {
        series.push(...b.qdot.map((_, j) => ({ label: `q̇${j}`, stroke: PALETTE[j % PALETTE.length], width: 1 })));
        opts = { legend: { show: false } };
      }
      const o = { ...common(s.el, s.title), ...opts, series } as uPlot.Options;
      s.el.querySelector(".plot-body")?.remove();
      const body = document.createElement("div");
      body.className = "plot-body";
      s.el.appendChild(body);
      this.plots.set(s.kind, new uPlot(o, this.data(s.kind), body));
    }
    this.layout = b.layout;
    this.resize();
  }

  private data(kind: Kind): uPlot.AlignedData {
    const b = this.buf;
    switch (kind) {
      case "violations":
        return [b.t, ...b.violations] as uPlot.AlignedData;
      case "sparsity":
        return [b.t, b.joints, b.optimum] as uPlot.AlignedData;
      case "solve-time":
        return [b.t, b.solveUs] as uPlot.AlignedData;
      default:
        return [b.t, ...b.qdot] as uPlot.AlignedData;
    }
  }

  draw(): void {
    if (this.paused) return;
    if (this.layout !== this.buf.layout || this.plots.size === 0) this.build();
    else this.resize(); // the legends settle after the first layout
    const last = this.buf.lastT;
    for (const s of this.specs) {
      const p = this.plots.get(s.kind);
      if (!p) continue;
      p.setData(this.data(s.kind), false);
      const hi = last ?? 0;
      p.setScale("x", { min: Math.max(0, hi - this.buf.window), max: Math.max(hi, this.buf.window) });
      s.el.dataset.points = String(this.buf.t.length);
      s.el.dataset.lastT = last === null ? "" : last.toFixed(3);
      s.el.dataset.draws = String(Number(s.el.dataset.draws ?? 0) + 1);
    }
  }
}
