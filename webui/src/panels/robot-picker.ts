/** The robot picker: the presets grouped by the robot model they run; picking one loads it. */
import { api } from "../api";
import { $, h } from "../dom";
import { byModel } from "../presets";
import type { Store } from "../store";

export class RobotPicker {
  constructor(
    private readonly store: Store,
    private readonly error: (err: unknown) => void,
    private readonly onSwitch: () => Promise<void>,
  ) {
    const sel = $<HTMLSelectElement>("preset");
    store.on(["presets"], (s) => {
      const list = s.presets;
      if (!list) return;
      sel.replaceChildren(
        ...byModel(list.presets).map((g) =>
          h("optgroup", { label: g.label, "data-model": g.model }, ...g.presets.map((p) => h("option", { value: p.name, title: p.description }, p.name.replace(/_/g, " ")))),
        ),
      );
      sel.value = list.current;
      const cur = list.presets.find((p) => p.name === list.current);
      $("robot").title = cur ? `${cur.model}: ${cur.description}` : "";
      $("robot").dataset.model = cur?.model ?? "";
    });
    sel.addEventListener("change", async () => {
      const name = sel.value;
      try {
        await api.setPreset(name);
        await this.onSwitch();
      } catch (err) {
        this.error(err);
        sel.value = this.store.state.presets?.current ?? sel.value;
      }
    });
  }
}
