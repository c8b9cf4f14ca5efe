/** The robot picker's grouping: presets by the robot model they run. */
import type { PresetInfo } from "./api";

const MODEL_NAMES: Record<string, string> = {
  dual_iiwa: "Dual KUKA iiwa14 (turntable)",
  iiwa: "KUKA iiwa14",
  ur5: "UR5",
  ur5e: "UR5e",
  panda: "Franka Panda",
  dual_panda: "Dual Franka Panda",
};

export function modelLabel(model: string): string {
  return MODEL_NAMES[model] ?? model.replace(/_/g, " ");
}

/** Models in the order they first appear, each with its presets in the list's order. */
export function byModel(presets: readonly PresetInfo[]): { model: string; label: string; presets: PresetInfo[] }[] {
  const groups = new Map<string, PresetInfo[]>();
  for (const p of presets) groups.set(p.model, [...(groups.get(p.model) ?? []), p]);
  return [...groups].map(([model, ps]) => ({ model, label: modelLabel(model), presets: ps }));
}
