/** One uPlot time-series chart in a `.plot` card: a title, our own legend (uPlot's is too big for
 *  small cards), a fixed y range supplied by the caller, the x window supplied by the caller. */
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import { logSplits, tickLabels, type Range } from "./scales";

export interface SeriesSpec {
  label: string;
  stroke: string;
  dash?: number[];
  width?: number;
}

export interface LegendItem {
  label: string;
  color: string;
  /** "solid" | "dashed" | "dotted" line sample, or a filled swatch */
  style: "solid" | "dashed" | "dotted" | "swatch";
  title?: string;
}

export class TimePlot {
  private chart: uPlot | null = null;
  private readonly body: HTMLElement;
  private readonly legend: HTMLElement;
  private yRange: Range = [0, 1];

  constructor(
    readonly el: HTMLElement,
    title: string,
    private readonly log = false,
  ) {
    const head = document.createElement("div");
    head.className = "plot-head";
    const h = document.createElement("span");
    h.className = "plot-title";
    h.textContent = title;
    this.legend = document.createElement("span");
    this.legend.className = "legend";
    head.append(h, this.legend);
    this.body = document.createElement("div");
    this.body.className = "plot-body";
    el.replaceChildren(head, this.body);
  }

  /** (Re)create the chart for these series (the x column comes first in the data). */
  build(series: SeriesSpec[], data: uPlot.AlignedData): void {
    this.chart?.destroy();
    const { width, height } = this.size();
    const opts: uPlot.Options = {
      width,
      height,
      legend: { show: false },
      cursor: { show: false },
      scales: {
        x: { time: false },
        y: this.log ? { distr: 3, log: 10, range: () => this.yRange } : { range: () => this.yRange },
      },
      axes: [
        { size: 26, font: "10px system-ui", ticks: { size: 3 }, values: (_u, vals) => tickLabels(vals) },
        {
          size: 46,
          space: 24,
          ...(this.log
            ? {
                splits: (u: uPlot, _i: number, min: number, max: number) => logSplits(min, max, u.bbox.height / devicePixelRatio),
                filter: (_u: uPlot, splits: number[]) => splits, // label every split we chose
              }
            : {}),
          font: "10px system-ui",
          ticks: { size: 3 },
          // log axes: the floor stands for "this small or smaller" (0 included)
          values: (_u, vals) => {
            const labels = tickLabels(vals);
            return vals.map((v, i) => (this.log && v !== null && v <= this.yRange[0] * 1.0001 ? `≤${labels[i]}` : labels[i]));
          },
        },
      ],
      series: [{ label: "t [s]" }, ...series.map((s) => ({ label: s.label, stroke: s.stroke, width: s.width ?? 1.5, dash: s.dash }))],
    };
    this.chart = new uPlot(opts, data, this.body);
  }

  get built(): boolean {
    return this.chart !== null;
  }

  setLegend(items: LegendItem[]): void {
    const key = JSON.stringify(items);
    if (this.legend.dataset.key === key) return;
    this.legend.dataset.key = key;
    this.legend.replaceChildren(
      ...items.map((it) => {
        const span = document.createElement("span");
        span.className = "legend-item";
        if (it.title) span.title = it.title;
        const mark = document.createElement("i");
        mark.className = `mark ${it.style}`;
        mark.style.setProperty("--c", it.color);
        span.append(mark, document.createTextNode(it.label));
        return span;
      }),
    );
  }

  update(data: uPlot.AlignedData, x: Range, y: Range): void {
    if (!this.chart) return;
    this.resize();
    this.yRange = y;
    this.chart.batch(() => {
      this.chart!.setData(data, true);
      this.chart!.setScale("x", { min: x[0], max: x[1] });
    });
  }

  private size(): { width: number; height: number } {
    const r = this.body.getBoundingClientRect();
    return { width: Math.max(120, Math.floor(r.width)), height: Math.max(50, Math.floor(r.height)) };
  }

  resize(): void {
    if (!this.chart) return;
    const { width, height } = this.size();
    if (width !== this.chart.width || height !== this.chart.height) this.chart.setSize({ width, height });
  }
}
