/** What a robot's last step did, for its status badge: the solve status and, when the solve
 *  failed, which safe stop acted — the hard level solved alone (every hard row and joint limit
 *  held, closest to braking) or the brake (the hard level is infeasible there) — with the
 *  conflict's members named by task and joint. */
import type { ConflictRow, TelemetryRecord } from "./api";

export type Fallback = TelemetryRecord["fallback"];

export interface StepBadge {
  text: string;
  title: string;
  cls: string;
}

const FALLBACK_TEXT: Record<Fallback, string> = {
  none: "",
  hard_level: "hard-level stop",
  brake: "brake",
};

/** The badge of robot `robot`'s step (`status` undefined before its first step). */
export function stepBadge(
  robot: string,
  m: { status?: string; ok?: boolean; fallback?: Fallback; conflict?: readonly ConflictRow[] },
): StepBadge {
  if (m.status === undefined) return { text: `${robot} –`, title: `robot ${robot}: no step yet`, cls: "pill" };
  if (m.ok !== false) return { text: `${robot} ${m.status}`, title: `robot ${robot}'s last step: ${m.status}`, cls: "pill ok" };
  const fallback = m.fallback ?? "brake";
  const how =
    fallback === "hard_level"
      ? "it applies the command closest to braking that meets every hard row and joint limit"
      : "the hard level cannot be met here: it brakes within its acceleration limits";
  const members = (m.conflict ?? []).map((c) => c.message ?? `${c.task}[${c.row}]`);
  const why = members.length ? `; in conflict: ${members.join("; ")}` : "";
  // short, so that the badge is never cut: which stop acted is its colour and its tooltip
  return {
    text: `${robot} ${m.status} ⚠`,
    title: `robot ${robot}'s last step failed (${m.status}), ${FALLBACK_TEXT[fallback] || "safe stop"}: ${how}${why}`,
    cls: fallback === "hard_level" ? "pill warn" : "pill bad",
  };
}
