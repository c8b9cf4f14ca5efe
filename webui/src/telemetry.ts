/** The last `window` seconds (simulated time) of the telemetry stream, as plot columns. */
import type { TelemetryMessage } from "./api";

export const LOG_FLOOR = 1e-9; // log-scale plots show 0 here

export class TelemetryBuffer {
  t: number[] = [];
  levels: string[] = [];
  violations: (number | null)[][] = [];
  joints: (number | null)[] = [];
  optimum: (number | null)[] = [];
  solveUs: (number | null)[] = [];
  qdot: (number | null)[][] = [];
  generation = -1;
  /** incremented when the series layout (levels, joint count) changes: plots are rebuilt */
  layout = 0;
  received = 0;

  constructor(public window = 10) {}

  clear(): void {
    this.t = [];
    this.joints = [];
    this.optimum = [];
    this.solveUs = [];
    this.violations = this.levels.map(() => []);
    this.qdot = this.qdot.map(() => []);
  }

  push(m: TelemetryMessage): void {
    this.received++;
    if (m.levels === undefined) return; // no step yet
    const last = this.t.length ? this.t[this.t.length - 1] : -Infinity;
    if (m.generation !== this.generation || m.t < last) {
      this.generation = m.generation;
      this.clear();
    } else if (m.t === last) {
      return; // paused: the same step again
    }
    const nq = m.qdot_cmd?.length ?? 0;
    if (!sameNames(m.levels, this.levels) || nq !== this.qdot.length) {
      this.levels = [...m.levels];
      this.qdot = Array.from({ length: nq }, () => []);
      this.layout++;
      this.clear();
    }
    this.t.push(m.t);
    this.levels.forEach((_, i) => {
      const v = m.violations?.[i];
      this.violations[i].push(v === null || v === undefined ? null : Math.max(v, LOG_FLOOR));
    });
    this.joints.push(m.joints_actuated ?? null);
    this.optimum.push(m.joints_actuated_optimum ?? null);
    this.solveUs.push(m.solver_time_s == null ? null : m.solver_time_s * 1e6);
    for (let j = 0; j < nq; j++) this.qdot[j].push(m.qdot_cmd?.[j] ?? null);
    this.trim();
  }

  private trim(): void {
    const tmin = this.t[this.t.length - 1] - this.window;
    let k = 0;
    while (k < this.t.length && this.t[k] < tmin) k++;
    if (k === 0) return;
    this.t.splice(0, k);
    for (const col of [this.joints, this.optimum, this.solveUs, ...this.violations, ...this.qdot])
      col.splice(0, k);
  }

  get lastT(): number | null {
    return this.t.length ? this.t[this.t.length - 1] : null;
  }
}

function sameNames(a: readonly string[], b: readonly string[]): boolean {
  return a.length === b.length && a.every((x, i) => x === b[i]);
}
