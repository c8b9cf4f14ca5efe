/** The last `window` seconds (simulated time) of the telemetry stream as plot columns: the main
 *  robot (A) and, sampled at the same messages, the ghost (B; null while it is off). */
import type { StepMessage, TelemetryMessage } from "./telemetry-message";

/** Violations below this are drawn on it (a log axis has no 0; numerical noise is ~1e-16). */
export const LOG_FLOOR = 1e-8;

export interface RobotColumns {
  /** per level of `levels` */
  violations: (number | null)[][];
  joints: (number | null)[];
  solveUs: (number | null)[];
}

function emptyColumns(levels: number): RobotColumns {
  return { violations: Array.from({ length: levels }, () => []), joints: [], solveUs: [] };
}

export class TelemetryBuffer {
  t: number[] = [];
  levels: string[] = [];
  a: RobotColumns = emptyColumns(0);
  b: RobotColumns = emptyColumns(0);
  optimum: (number | null)[] = [];
  /** |q̇ commanded| of the main robot, per joint */
  qdot: (number | null)[][] = [];
  /** the main robot's joint names, in the order of `qdot` (empty until the server names them) */
  jointNames: string[] = [];
  generation = -1;
  /** incremented when the series layout (levels, joint count) changes: plots are rebuilt */
  layout = 0;
  /** a ghost sample is in the window */
  ghostSeen = false;

  constructor(public window = 10) {}

  clear(): void {
    this.t = [];
    this.optimum = [];
    this.a = emptyColumns(this.levels.length);
    this.b = emptyColumns(this.levels.length);
    this.qdot = this.qdot.map(() => []);
    this.ghostSeen = false;
  }

  push(m: TelemetryMessage): void {
    if (m.levels === undefined) return; // no step yet
    const last = this.t.length ? this.t[this.t.length - 1] : -Infinity;
    if (m.generation !== this.generation || m.t < last) {
      this.generation = m.generation;
      this.clear();
    } else if (m.t === last) {
      return; // paused: the same step again
    }
    const nq = m.qdot_cmd?.length ?? 0;
    if (nq !== this.qdot.length) {
      this.levels = [...m.levels]; // another robot: nothing to keep
      this.qdot = Array.from({ length: nq }, () => []);
      this.layout++;
      this.clear();
    } else if (!sameNames(m.levels, this.levels)) {
      this.relevel(m.levels); // a priority change: keep the history, it is the point of the plot
      this.layout++;
    }
    if (m.joints && !sameNames(m.joints, this.jointNames)) {
      this.jointNames = [...m.joints];
      this.layout++;
    }
    this.t.push(m.t);
    this.optimum.push(m.joints_actuated_optimum ?? null);
    this.pushRobot(this.a, m);
    this.pushRobot(this.b, m.ghost);
    if (m.ghost) this.ghostSeen = true;
    for (let j = 0; j < nq; j++) {
      const v = m.qdot_cmd?.[j];
      this.qdot[j].push(v === null || v === undefined ? null : v);
    }
    this.trim();
  }

  /** New level names or order: each level keeps its column (by name), a new one starts empty. */
  private relevel(names: readonly string[]): void {
    const n = this.t.length;
    const pick = (cols: RobotColumns) =>
      names.map((name) => {
        const i = this.levels.indexOf(name);
        return i >= 0 ? cols.violations[i] : Array.from({ length: n }, () => null);
      });
    this.a.violations = pick(this.a);
    this.b.violations = pick(this.b);
    this.levels = [...names];
  }

  private pushRobot(cols: RobotColumns, m: StepMessage | undefined): void {
    this.levels.forEach((name, i) => {
      // by name: the ghost's levels are the same stack's, but need not be in the same order
      const k = m?.levels ? m.levels.indexOf(name) : -1;
      const v = k >= 0 ? m?.violations?.[k] : null;
      cols.violations[i].push(v === null || v === undefined ? null : Math.max(v, LOG_FLOOR));
    });
    cols.joints.push(m?.joints_actuated ?? null);
    cols.solveUs.push(m?.solver_time_s == null ? null : m.solver_time_s * 1e6);
  }

  private trim(): void {
    const tmin = this.t[this.t.length - 1] - this.window;
    let k = 0;
    while (k < this.t.length && this.t[k] < tmin) k++;
    if (k === 0) return;
    this.t.splice(0, k);
    for (const col of [this.optimum, ...this.qdot, ...columns(this.a), ...columns(this.b)]) col.splice(0, k);
    this.ghostSeen = this.b.joints.some((v) => v !== null);
  }

  get lastT(): number | null {
    return this.t.length ? this.t[this.t.length - 1] : null;
  }
}

function columns(c: RobotColumns): (number | null)[][] {
  return [c.joints, c.solveUs, ...c.violations];
}

function sameNames(a: readonly string[], b: readonly string[]): boolean {
  return a.length === b.length && a.every((x, i) => x === b[i]);
}
