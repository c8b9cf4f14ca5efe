/** The robot picker's grouping: presets by the robot they run, labelled as the server names it. */
import type { PresetInfo } from "./api";

/** Robots in the order they first appear, each with its presets in the list's order. */
export function byModel(presets: readonly PresetInfo[]): { model: string; label: string; presets: PresetInfo[] }[] {
  const groups = new Map<string, { label: string; presets: PresetInfo[] }>();
  for (const p of presets) {
    const g = groups.get(p.robot.name) ?? { label: p.robot.label, presets: [] };
    g.presets.push(p);
    groups.set(p.robot.name, g);
  }
  return [...groups].map(([model, g]) => ({ model, label: g.label, presets: g.presets }));
}
