/** One message of WS /ws/telemetry, as the page reads it. The schema is the OpenAPI component
 *  `TelemetryMessage` (server/api/ws_models.py; the server's tests hold live messages to it).
 *  It is written here by hand because its fields are *absent* until known (before the first
 *  step, while the ghost is off), which the generated types render as present-but-null. */
import type { FailureReport, Method, Phase, QPBackend, Regularization, TelemetryRecord, Verification } from "./api";

type StepFields = Pick<
  TelemetryRecord,
  | "levels"
  | "violations"
  | "joints_actuated"
  | "status"
  | "ok"
  | "solver_time_s"
  | "solve_wall_time_s"
  | "control_time_s"
  | "step_time_s"
  | "progress"
  | "progress_rate"
  | "distances"
  | "hard_violation"
  | "q"
  | "qdot_cmd"
  | "qdot_meas"
  | "solves"
  | "fallback"
  | "hard_satisfiable"
  | "conflict"
  | "stack_version"
>;

export interface StepMessage extends Partial<StepFields> {
  step: number;
  t: number;
  verification?: Verification | null;
}

/** The ghost robot's step, with the solver it runs. */
export interface GhostMessage extends StepMessage {
  method: Method;
  regularization: Regularization;
  gamma: number | null;
  qp_backend: QPBackend;
}

export interface TelemetryMessage extends StepMessage {
  type: string;
  loop_late?: boolean;
  late_s?: number;
  running?: boolean;
  preset: string;
  version: number;
  generation: number;
  paused: boolean;
  ts?: number;
  segment?: number;
  /** the timeline segment or assembly cycle in force (absent or null: none) */
  phase?: Phase | null;
  events: string[];
  failures: number;
  realtime_factor: number | null;
  /** the preset's sparsest joint count, drawn as a line when known */
  joints_actuated_optimum?: number | null;
  /** the robot's joint names, in the order of q, qdot_cmd and qdot_meas */
  joints?: string[];
  /** every command the loop applied, by fallback: steps, max hard violation, misses */
  applied?: Record<string, { steps: number; hard_violation_max: number | null; misses: number }>;
  /** increments at every reset and preset switch */
  epoch?: number;
  /** failed steps of robot A: last minute, since the session and the server started */
  failure_counts?: FailureReport | null;
  ghost?: GhostMessage;
}
