/** A new target from where a frame is now: a frame_position task's target is the frame's
 *  position [m], a frame_orientation task's its orientation (quaternion w, x, y, z). */
import type { FramePose } from "./api";

/** Which part of a frame's pose fills the target of a task type (none: not a pose target). */
export const POSE_TARGET: Readonly<Record<string, "position" | "orientation">> = {
  frame_position: "position",
  frame_orientation: "orientation",
};

/** The target of a `type` task on `frame` from the poses (null when there is none to take). */
export function targetFromPose(type: string, frame: string, poses: readonly FramePose[]): number[] | null {
  const part = POSE_TARGET[type];
  const pose = poses.find((p) => p.name === frame);
  const v = part && pose ? pose[part] : null;
  // a few decimals: 0.1 mm and 1e-6 of a quaternion, not the float noise of a pose
  return v ? v.map((x) => Number(x.toFixed(part === "position" ? 4 : 6))) : null;
}
