/** The REST client: fetch, typed by the types generated from openapi.json (src/generated/). A
 *  reply that is not 2xx becomes an ApiError carrying the server's message, fields and conflict. */
import type { components, paths } from "./generated/api";

type Schemas = components["schemas"];
export type StackView = Schemas["StackResponse"];
export type StackDocument = Schemas["StackDocument"];
export type LevelSpec = Schemas["LevelSpec"];
export type TaskSpec = NonNullable<LevelSpec["tasks"]>[number];
export type TaskType = Schemas["TaskType"];
export type SolverSettings = Schemas["SolverSettingsModel"];
export type SolverUpdate = Schemas["SolverUpdate"];
export type SolverOptions = Schemas["Options"];
export type Method = Schemas["Method"];
export type Regularization = Schemas["Regularization"];
export type QPBackend = Schemas["QPBackend"];
export type Verification = Schemas["Verification"];
export type RobotInfo = Schemas["RobotInfo"];
export type GhostState = Schemas["GhostState"];
export type GhostRequest = Schemas["GhostRequest"];
export type Health = Schemas["Health"];
export type PresetList = Schemas["PresetList"];
export type PresetInfo = Schemas["PresetInfo"];
export type SimStatus = Schemas["SimStatusModel"];
export type LPPattern = Schemas["LPPattern"];
export type ConflictRow = Schemas["ConflictRow"];
export type ErrorResponse = Schemas["ErrorResponse"];
export type TelemetryRecord = Schemas["TelemetryRecord"];
export type FailureReport = Schemas["FailureReportModel"];
export type RobotFrames = Schemas["RobotFrames"];
export type Phase = Schemas["PhaseMessage"];
export type FramePose = Schemas["FramePose"];
export type ShareDocument = Schemas["ShareDocument"];
export type RecordingStatus = Schemas["RecordingStatus"];
export type ReplayPose = Schemas["ReplayPose"];
export type Robot = "main" | "ghost";

type Verb = "get" | "put" | "post" | "patch" | "delete";
type Op<P extends keyof paths, V extends Verb> = NonNullable<paths[P][V]>;
type Json<C> = C extends { content: { "application/json": infer J } } ? J : never;
type ReplyOf<O> = O extends { responses: { 200: infer R } } ? Json<R> : never;
type BodyOf<O> = O extends { requestBody: infer B } ? Json<NonNullable<B>> : never;
type PathOf<O> = O extends { parameters: { path: infer X } } ? X : never;
type QueryOf<O> = O extends { parameters: { query?: infer X } } ? X : never;

interface Init<O> {
  params?: PathOf<O>;
  query?: QueryOf<O>;
  body?: BodyOf<O>;
}

export class ApiError extends Error {
  constructor(
    public status: number,
    message: string,
    /** the offending fields, e.g. body.levels.1.gamma */
    public fields: string[] = [],
    /** an infeasible hard level: its irreducible set of conflicting task rows */
    public conflict: ConflictRow[] = [],
    /** the server's own message, without the request line */
    public reason = message,
  ) {
    super(message);
  }
}

/** The folder the page was served from: `/`, a visitor's session `/s/{id}/` (`taskstack serve
 *  --sessions N`) or a reverse proxy's prefix. Every API and WebSocket URL is relative to it. */
export function basePath(pathname = typeof location === "undefined" ? "/" : location.pathname): string {
  return pathname.slice(0, pathname.lastIndexOf("/") + 1) || "/";
}

/** An absolute API path (`/api/stack`, `/ws/telemetry`) under the page's {@link basePath}. */
export function apiPath(path: string, base = basePath()): string {
  return base + path.replace(/^\//, "");
}

function url(path: string, params?: object, query?: object): string {
  let out = apiPath(path).replace(/\{(\w+)\}/g, (_, k: string) =>
    encodeURIComponent(String((params as Record<string, unknown> | undefined)?.[k])),
  );
  const q = Object.entries(query ?? {}).filter(([, v]) => v !== undefined && v !== null);
  if (q.length) out += "?" + new URLSearchParams(q.map(([k, v]) => [k, String(v)])).toString();
  return out;
}

/** One request of the API: `path` is the schema's path template, `params` fill it. */
export async function call<P extends keyof paths, V extends Verb>(
  verb: V,
  path: P,
  init: Init<Op<P, V>> = {},
): Promise<ReplyOf<Op<P, V>>> {
  const method = verb.toUpperCase();
  const target = url(path, init.params as object | undefined, init.query as object | undefined);
  let res: Response;
  try {
    res = await fetch(target, {
      method,
      headers: init.body === undefined ? {} : { "content-type": "application/json" },
      body: init.body === undefined ? undefined : JSON.stringify(init.body),
    });
  } catch {
    throw new ApiError(0, `the server does not answer (${method} ${target})`);
  }
  const text = await res.text();
  let data: unknown = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch {
    data = null;
  }
  if (!res.ok) {
    const e = (data ?? {}) as Partial<ErrorResponse>;
    const reason = e.message || text || res.statusText || `HTTP ${res.status}`;
    throw new ApiError(
      res.status,
      `${method} ${target} rejected (${res.status}): ${reason}`,
      Array.isArray(e.detail) ? e.detail.map((d) => d.field ?? "") : [],
      Array.isArray(e.conflict) ? e.conflict : [],
      reason,
    );
  }
  return data as ReplyOf<Op<P, V>>;
}

export const api = {
  health: () => call("get", "/api/health"),
  presets: () => call("get", "/api/presets"),
  setPreset: (name: string) => call("post", "/api/session/preset", { body: { name } }),
  sim: (what: "reset" | "pause" | "resume" | "step") => call("post", `/api/sim/${what}`),
  speed: (factor: number) => call("put", "/api/sim/speed", { body: { factor } }),

  stack: () => call("get", "/api/stack"),
  putStack: (document: StackDocument) => call("put", "/api/stack", { body: document }),
  moveTask: (task: string, level: number, index: number | null) =>
    call("post", "/api/stack/move", { body: index === null ? { task, level } : { task, level, index } }),
  moveLevel: (from: number, to: number) => call("post", "/api/stack/levels/move", { body: { from, to } }),
  addLevel: (name?: string) => call("post", "/api/stack/levels", { body: name ? { name } : {} }),
  patchLevel: (k: number, fields: { gamma?: number | null; name?: string }) =>
    call("patch", "/api/stack/levels/{k}", { params: { k }, body: fields }),
  removeLevel: (k: number) => call("delete", "/api/stack/levels/{k}", { params: { k } }),
  addTask: (level: number, task: Record<string, unknown>) =>
    call("post", "/api/stack/tasks", { body: { level, task } }),
  patchTask: (name: string, fields: { enabled?: boolean; parameters?: Record<string, unknown> }) =>
    call("patch", "/api/stack/tasks/{name}", { params: { name }, body: fields }),
  removeTask: (name: string) => call("delete", "/api/stack/tasks/{name}", { params: { name } }),
  putTarget: (name: string, target: [number, number, number]) =>
    call("put", "/api/targets/{name}", { params: { name }, body: { target } }),
  taskTypes: () => call("get", "/api/task-types"),

  solver: () => call("get", "/api/solver"),
  putSolver: (fields: SolverUpdate) => call("put", "/api/solver", { body: fields }),
  solverOptions: () => call("get", "/api/solver/options"),

  ghost: () => call("get", "/api/ghost"),
  putGhost: (settings: GhostRequest) => call("put", "/api/ghost", { body: settings }),
  ghostOff: () => call("delete", "/api/ghost"),

  scene: () => call("get", "/api/scene"),
  resetCamera: () => call("post", "/api/scene/reset-camera"),
  syncGhost: () => call("post", "/api/ghost/sync"),

  lp: (robot: Robot = "main") => call("get", "/api/lp", { query: { robot } }),
  robotFrames: () => call("get", "/api/robot/frames"),

  share: () => call("get", "/api/share"),
  putShare: (doc: ShareDocument) => call("put", "/api/share", { body: doc }),
  postShare: (doc: ShareDocument) => call("post", "/api/shares", { body: doc }),
  getShare: (id: string) => call("get", "/api/shares/{id}", { params: { id } }),
  recording: (what: "start" | "stop" | "status") =>
    what === "status" ? call("get", "/api/recording/status") : call("post", `/api/recording/${what}`),
  recordingFile: () => call("get", "/api/recording"),
  /** draw the 3D robot at a replayed pose (`q` null: the live pose again) */
  replayPose: (q: number[] | null, joints?: string[]) =>
    call("put", "/api/recording/pose", { body: joints ? { q, joints } : { q } }),
  endReplayPose: () => call("delete", "/api/recording/pose"),
};
