/** The REST client of the page (server issue 5). Every reply that is not 2xx becomes ApiError. */
import type { StackView } from "./stack";

export interface Health {
  status: string;
  preset: string;
  paused: boolean;
  running: boolean;
  t: number;
  step: number;
  version: number;
  telemetry_clients: number;
  viser_url: string | null;
}

export interface PresetList {
  presets: { name: string; description: string; model: string }[];
  current: string;
}

export interface SolverSettings {
  method: string;
  regularization: string;
  gamma: number | null;
  rate_bounds: number | null;
  Ts: number;
  version: number;
  active_method: string;
  active_regularization: string;
}

export interface SimStatus {
  preset: string;
  paused: boolean;
  running: boolean;
  step: number;
  t: number;
  Ts: number;
  version: number;
  generation: number;
  failures: number;
  realtime_factor: number | null;
}

/** One message of WS /ws/telemetry (server/live.py LiveSession.message). */
export interface TelemetryMessage {
  type: string;
  preset: string;
  version: number;
  generation: number;
  paused: boolean;
  step: number;
  t: number;
  failures: number;
  realtime_factor: number | null;
  events: string[];
  levels?: string[];
  violations?: (number | null)[];
  joints_actuated?: number;
  /** the preset's sparsest joint count (the DOF its tasks pin), drawn as a line when known */
  joints_actuated_optimum?: number | null;
  status?: string;
  ok?: boolean;
  verification?: string | null;
  solver_time_s?: number | null;
  control_time_s?: number | null;
  step_time_s?: number | null;
  hard_violation?: number | null;
  progress?: Record<string, number | null>;
  distances?: Record<string, number | null>;
  q?: (number | null)[];
  qdot_cmd?: (number | null)[];
  qdot_meas?: (number | null)[];
}

export class ApiError extends Error {
  constructor(
    public status: number,
    message: string,
    public fields: string[] = [],
  ) {
    super(message);
  }
}

async function request<T>(method: string, path: string, body?: unknown): Promise<T> {
  let res: Response;
  try {
    res = await fetch(path, {
      method,
      headers: body === undefined ? {} : { "content-type": "application/json" },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch {
    throw new ApiError(0, `the server does not answer (${method} ${path})`);
  }
  const text = await res.text();
  let data: unknown = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch {
    data = null;
  }
  if (!res.ok) {
    const d = data as { message?: string; detail?: { field?: string }[] } | null;
    const msg = d?.message || text || res.statusText || `HTTP ${res.status}`;
    const fields = Array.isArray(d?.detail) ? d!.detail.map((e) => e.field ?? "") : [];
    throw new ApiError(res.status, `${method} ${path} rejected (${res.status}): ${msg}`, fields);
  }
  return data as T;
}

export const api = {
  health: () => request<Health>("GET", "/api/health"),
  presets: () => request<PresetList>("GET", "/api/presets"),
  setPreset: (name: string) => request<SimStatus>("POST", "/api/session/preset", { name }),
  stack: () => request<StackView>("GET", "/api/stack"),
  moveTask: (task: string, level: number, index: number | null) =>
    request<StackView>("POST", "/api/stack/move", index === null ? { task, level } : { task, level, index }),
  moveLevel: (from: number, to: number) =>
    request<StackView>("POST", "/api/stack/levels/move", { from, to }),
  patchLevel: (k: number, gamma: number | null) =>
    request<StackView>("PATCH", `/api/stack/levels/${k}`, { gamma }),
  patchTask: (name: string, enabled: boolean) =>
    request<StackView>("PATCH", `/api/stack/tasks/${encodeURIComponent(name)}`, { enabled }),
  solver: () => request<SolverSettings>("GET", "/api/solver"),
  putSolver: (fields: Partial<Pick<SolverSettings, "method" | "regularization" | "gamma" | "rate_bounds" | "Ts">>) =>
    request<SolverSettings>("PUT", "/api/solver", fields),
  sim: (what: "reset" | "pause" | "resume" | "step") => request<SimStatus>("POST", `/api/sim/${what}`),
};
