/** A recording file (format `taskstack-recording` 1, server/sim/recording.py): read, checked,
 *  and its figures — the same ones `taskstack replay --metrics` computes from the same records
 *  (steps, simulated time, failures, final progress, each level's largest violation). */
import { decompress, isGzip } from "./compress";

export const FORMAT = "taskstack-recording";
export const VERSION = 1;

/** One step record (StepRecord.to_json); null stands for a non-finite number. */
export interface RecordJson {
  step: number;
  t: number;
  q: number[];
  qdot_cmd: (number | null)[];
  levels: string[];
  violations: (number | null)[];
  joints_actuated: number;
  ok: boolean;
  status: string;
  solver_time_s: number | null;
  progress: Record<string, number>;
  progress_rate: Record<string, number>;
  segment?: number;
  stack_version?: number;
}

export interface RecordingFile {
  format: string;
  version: number;
  preset: string;
  ts: number;
  joints: string[];
  method: string;
  regularization: string;
  experiment: Record<string, unknown>;
  stacks: { version: number; step: number; document: Record<string, unknown> }[];
  records: RecordJson[];
  metrics?: MetricsJson;
}

/** The part of the metrics JSON (server/sim/metrics.py) the page shows. */
export interface MetricsJson {
  steps: number;
  duration_s: number;
  failures: number;
  progress_final: Record<string, number | null>;
  levels: { name: string; violation_max: number | null }[];
}

export class RecordingError extends Error {}

/** A file's bytes (JSON or gzip-compressed JSON) as a recording; what is wrong, named. */
export async function readRecording(bytes: Uint8Array): Promise<RecordingFile> {
  const raw = isGzip(bytes) ? await decompress(bytes, "gzip") : bytes;
  let data: Partial<RecordingFile>;
  try {
    data = JSON.parse(new TextDecoder().decode(raw)) as Partial<RecordingFile>;
  } catch (err) {
    throw new RecordingError(`not JSON: ${(err as Error).message}`);
  }
  if (data?.format !== FORMAT) throw new RecordingError(`format: expected "${FORMAT}", got ${JSON.stringify(data?.format)}`);
  if (data.version !== VERSION) throw new RecordingError(`version: expected ${VERSION}, got ${JSON.stringify(data.version)}`);
  if (!(typeof data.ts === "number" && data.ts > 0)) throw new RecordingError("ts: a control period > 0 is required");
  if (!Array.isArray(data.records)) throw new RecordingError("records: expected a list of step records");
  data.records.forEach((r, i) => {
    if (typeof r?.t !== "number" || !Array.isArray(r.q) || !Array.isArray(r.levels) || !Array.isArray(r.violations))
      throw new RecordingError(`records.${i}: expected a step record (t, q, levels, violations)`);
  });
  return data as RecordingFile;
}

const num = (v: number | null | undefined): number => (v === null || v === undefined ? NaN : v);

/** The figures of the records, computed as server/sim/metrics.py's compute_metrics does. */
export function figuresOf(rec: RecordingFile): MetricsJson {
  const recs = rec.records;
  const perLevel = new Map<string, number>();
  for (const r of recs) {
    if (!r.ok) continue;
    r.levels.forEach((name, i) => {
      const v = num(r.violations[i]);
      const prev = perLevel.get(name);
      perLevel.set(name, prev === undefined ? v : Number.isNaN(prev) || Number.isNaN(v) ? NaN : Math.max(prev, v));
    });
  }
  const last = recs[recs.length - 1];
  const progress: Record<string, number | null> = {};
  if (last) for (const [k, s] of Object.entries(last.progress)) progress[k] = s + rec.ts * (last.progress_rate[k] ?? 0);
  return {
    steps: recs.length,
    duration_s: recs.length * rec.ts,
    failures: recs.filter((r) => !r.ok).length,
    progress_final: progress,
    levels: [...perLevel].map(([name, v]) => ({ name, violation_max: Number.isFinite(v) ? v : null })),
  };
}

/** One line of figures; the record panel (server's metrics) and the replay (the page's) agree. */
export function figuresText(m: MetricsJson): string {
  const fmt = (v: number | null, f: (x: number) => string) => (v === null || !Number.isFinite(v) ? "–" : f(v));
  const progress = Object.entries(m.progress_final).map(([k, v]) => `${k} ${fmt(v, (x) => x.toFixed(4))}`);
  const levels = m.levels.map((l) => `${l.name} ${fmt(l.violation_max, (x) => x.toPrecision(3))}`);
  return [
    `${m.steps} steps`,
    `${m.duration_s.toFixed(3)} s`,
    `${m.failures} failed`,
    ...(progress.length ? [`progress: ${progress.join(", ")}`] : []),
    ...(levels.length ? [`max violation: ${levels.join(", ")}`] : []),
  ].join(" · ");
}
