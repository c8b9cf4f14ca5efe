/** The task stack: one card per level (0 hard and locked, then highest priority first), a chip
 *  per task. Drag chips between levels or level headers to reorder; ▲▼ for the keyboard; γ,
 *  rename and remove per level; switch, select (parameters) and remove per task. */
import { api, type StackDocument, type TaskSpec } from "../api";
import { button, fmt, h, keepFocus } from "../dom";
import { draggable, dropTarget as registerDrop, type Payload } from "../drag";
import type { Editor } from "../edits";
import { HARD_COLOR, levelColorOf, levelColors } from "../plots/colors";
import {
  conflictByTask,
  dropIndex,
  gammaToSlider,
  levelViolation,
  sliderToGamma,
  stepLevel,
  tasksOf,
  violationClass,
} from "../stack";
import type { PageState, Store } from "../store";

export class StackPanel {
  private rendered = "";
  private revealed: string | null = null;

  constructor(
    private readonly root: HTMLElement,
    private readonly store: Store,
    private readonly editor: Editor,
    private readonly error: (err: unknown) => void,
  ) {
    store.on(["view", "busy", "conflict", "selection", "solver"], () => this.render());
    store.on(["last"], () => this.updateViolations());
  }

  /** Re-render when what the panel shows changed; `force` after a refused edit (inputs back). */
  render(force = false): void {
    const s = this.store.state;
    const d = s.view?.document;
    if (!d) {
      this.root.textContent = "loading the stack…";
      this.rendered = "";
      return;
    }
    const key = JSON.stringify([d, [...s.busy], s.conflict, s.selection, s.solver?.gamma ?? null]);
    if (key === this.rendered && !force) return;
    this.rendered = key;
    levelColors.assign(d.levels.slice(1).map((l) => l.name)); // distinct, and kept by name
    const restore = keepFocus(this.root);
    const zone = h("div", { class: "new-level", "data-testid": "new-level" }, "+ drop a task here: new lowest level");
    this.dropTarget(zone, d.levels.length, false);
    this.root.replaceChildren(...d.levels.map((_, k) => this.levelCard(d, k, s)), zone);
    this.root.dataset.version = String(s.view!.version);
    this.root.classList.toggle("busy", s.busy.size > 0);
    restore();
    this.updateViolations();
    const sel = s.selection;
    if (sel?.kind === "task" && sel.name !== this.revealed) {
      // a task just selected (or just added): show its chip
      this.revealed = sel.name;
      this.root.querySelector(`[data-task="${CSS.escape(sel.name)}"]`)?.scrollIntoView({ block: "nearest" });
    } else if (sel?.kind !== "task") this.revealed = null;
  }

  private colorOf(d: StackDocument, k: number): string {
    return k === 0 ? HARD_COLOR : levelColorOf(d.levels[k].name);
  }

  private levelCard(d: StackDocument, k: number, s: PageState): HTMLElement {
    const lv = d.levels[k];
    const hard = k === 0;
    const card = h("div", {
      class: `level${hard ? " hard" : ""}${s.busy.has(`level:${k}`) ? " pending" : ""}`,
      "data-testid": `level-${k}`,
      "data-level": k,
      "data-name": lv.name,
    });
    card.style.setProperty("--level-color", this.colorOf(d, k));
    const head = h("div", { class: "level-head" });
    const title = h("span", { class: "level-title", title: hard ? "level 0: hard constraints, always first" : `level ${k}: ${lv.name} (drag to reorder; double-click to rename)` },
      hard ? `0 · hard · ${lv.name}` : `${k} · ${lv.name}`);
    head.append(title);
    if (hard) {
      head.append(h("span", { class: "locked" }, "locked"));
    } else {
      draggable(head, card, { kind: "level", id: String(k) });
      title.addEventListener("dblclick", () => this.rename(title, k, lv.name));
      const n = d.levels.length;
      head.append(
        h("span", { class: "viol unknown", "data-testid": `violation-${k}` }, "–"),
        this.gammaRow(d, k),
        button("▲", `move level ${k} up`, `level-up-${k}`, () => this.levelMove(k, k - 1), k > 1),
        button("▼", `move level ${k} down`, `level-down-${k}`, () => this.levelMove(k, k + 1), k < n - 1),
        button("✎", `rename level ${k}`, `rename-level-${k}`, () => this.rename(title, k, lv.name)),
        button("×", `remove level ${k} and its tasks`, `remove-level-${k}`, () => this.removeLevel(k, lv.name)),
      );
    }
    card.append(head);
    const conflict = conflictByTask(s.conflict?.rows ?? []);
    const chips = h("div", { class: "chips" });
    for (const t of tasksOf(d, k)) chips.append(this.chip(d, k, t, s, conflict.get(t.name)));
    if (!tasksOf(d, k).length) chips.append(h("span", { class: "empty" }, hard ? "no hard task" : "empty: drop a task here"));
    card.append(chips);
    if (!hard) this.dropTarget(card, k, true);
    return card;
  }

  private gammaRow(d: StackDocument, k: number): HTMLElement {
    const lv = d.levels[k];
    const def = this.store.state.solver?.gamma ?? null;
    const num = h("input", {
      type: "number", min: "0", step: "any", "data-testid": `gamma-${k}`,
      placeholder: def === null ? "auto" : String(def),
      title: "γ of this level (empty = the solver's default)",
    });
    num.value = lv.gamma == null ? "" : String(lv.gamma);
    const slider = h("input", { type: "range", min: "-2", max: "6", step: "0.05", "data-testid": `gamma-slider-${k}`, title: "γ, log scale 0.01 … 10⁶" });
    slider.value = String(gammaToSlider(lv.gamma ?? def ?? 100));
    const send = (g: number | null) => {
      const cur = this.store.state.view?.document.levels.findIndex((l) => l.name === lv.name) ?? k;
      void this.editor.stack(`γ of ${lv.name}`, () => api.patchLevel(cur, { gamma: g }), { busy: `level:${cur}` });
    };
    num.addEventListener("change", () => {
      const text = num.value.trim();
      if (text === "") return send(null);
      const g = Number(text);
      if (!(Number.isFinite(g) && g > 0)) {
        this.error(new Error(`γ of level ${k} must be a number > 0, got '${text}'`));
        this.render(true);
        return;
      }
      send(g);
    });
    num.addEventListener("keydown", (e) => e.key === "Enter" && num.blur());
    slider.addEventListener("input", () => (num.value = String(sliderToGamma(Number(slider.value)))));
    slider.addEventListener("change", () => send(sliderToGamma(Number(slider.value))));
    return h("div", { class: "gamma" }, h("span", {}, "γ"), num, slider);
  }

  private chip(d: StackDocument, k: number, t: TaskSpec, s: PageState, conflictRows: number[] | undefined): HTMLElement {
    const name = t.name;
    const off = t.enabled === false;
    const selected = s.selection?.kind === "task" && s.selection.name === name;
    const c = h("div", {
      class: `chip${off ? " off" : ""}${selected ? " selected" : ""}${conflictRows ? " conflict" : ""}${s.busy.has(`task:${name}`) ? " pending" : ""}`,
      "data-testid": `task-${name}`,
      "data-task": name,
      title: `${name} (${t.type})${off ? " — switched off" : ""}${conflictRows ? ` — in conflict: rows ${conflictRows.join(", ")}` : ""}; click for its parameters`,
    });
    const toggle = h("input", { type: "checkbox", "data-testid": `enable-${name}`, title: off ? "switched off: click to switch on" : "switch this task off" });
    toggle.checked = !off;
    toggle.addEventListener("click", (e) => e.stopPropagation());
    toggle.addEventListener("change", () =>
      void this.editor.stack(`${toggle.checked ? "switch on" : "switch off"} ${name}`, () => api.patchTask(name, { enabled: toggle.checked }), { busy: `task:${name}` }),
    );
    const label = h("span", { class: "chip-name" }, name);
    // the left edge is a grip, not the checkbox: a press there starts a drag like the rest
    if (k > 0) c.append(h("span", { class: "chip-grip", "aria-hidden": "true", "data-testid": `grip-${name}` }, "⠿"));
    c.append(toggle, label);
    if (conflictRows) c.append(h("span", { class: "conflict-rows", title: "hard rows in conflict" }, `${conflictRows.length > 1 ? "rows" : "row"} ${conflictRows.join(",")}`));
    if (k > 0) {
      draggable(c, c, { kind: "task", id: name });
      const up = stepLevel(d, name, -1);
      const down = stepLevel(d, name, 1);
      c.append(
        button("▲", `move ${name} one level up`, `task-up-${name}`, () => up !== null && this.taskMove(name, up, null), up !== null),
        button("▼", `move ${name} one level down`, `task-down-${name}`, () => down !== null && this.taskMove(name, down, null), down !== null),
      );
    }
    c.append(button("×", `remove task ${name}`, `remove-task-${name}`, () => this.removeTask(name), true, "remove"));
    c.addEventListener("click", () => this.store.set({ selection: selected ? null : { kind: "task", name } }));
    return c;
  }

  private rename(title: HTMLElement, k: number, old: string): void {
    const input = h("input", { type: "text", class: "rename", "data-testid": `level-name-${k}`, value: old, "aria-label": `name of level ${k}` });
    title.replaceChildren(input);
    input.focus();
    input.select();
    let done = false;
    const finish = (send: boolean) => {
      if (done) return;
      done = true;
      const name = input.value.trim();
      if (send && name && name !== old) void this.editor.stack(`rename ${old}`, () => api.patchLevel(k, { name }), { busy: `level:${k}` });
      else this.render(true);
    };
    input.addEventListener("keydown", (e) => {
      e.stopPropagation();
      if (e.key === "Enter") finish(true);
      if (e.key === "Escape") finish(false);
    });
    input.addEventListener("blur", () => finish(true));
    input.addEventListener("pointerdown", (e) => e.stopPropagation());
  }

  private dropTarget(el: HTMLElement, level: number, acceptsLevels: boolean): void {
    registerDrop(
      el,
      (p: Payload) => p.kind === "task" || acceptsLevels,
      (p: Payload, under: Element) => {
        const d = this.store.state.view?.document;
        if (!d) return;
        if (p.kind === "task") {
          const before = under.closest<HTMLElement>(".chip")?.dataset.task ?? null;
          this.taskMove(p.id, level, dropIndex(d, p.id, level, before));
        } else {
          this.levelMove(Number(p.id), level);
        }
      },
    );
  }

  private taskMove(task: string, level: number, index: number | null): void {
    void this.editor.stack(`move ${task}`, () => api.moveTask(task, level, index), { busy: `task:${task}` });
  }

  private levelMove(from: number, to: number): void {
    if (from === to) return;
    void this.editor.stack(`move level ${from}`, () => api.moveLevel(from, to), { busy: `level:${from}` });
  }

  private removeLevel(k: number, name: string): void {
    void this.editor.stack(`remove level ${name}`, () => api.removeLevel(k), { busy: `level:${k}` });
  }

  private removeTask(name: string): void {
    const sel = this.store.state.selection;
    void this.editor.stack(`remove ${name}`, () => api.removeTask(name), { busy: `task:${name}` }).then((ok) => {
      if (ok && sel?.kind === "task" && sel.name === name) this.store.set({ selection: null });
    });
  }

  updateViolations(): void {
    const d = this.store.state.view?.document;
    const m = this.store.state.last;
    if (!d) return;
    for (let k = 1; k < d.levels.length; k++) {
      const el = this.root.querySelector<HTMLElement>(`[data-testid="violation-${k}"]`);
      if (!el) continue;
      const v = levelViolation(d, k, m?.levels, m?.violations);
      const cls = `viol ${violationClass(v)}`;
      const text = v === undefined ? "–" : v === null ? "no solution" : `ℓ1 ${fmt(v)}`;
      if (el.className !== cls) el.className = cls;
      if (el.textContent !== text) el.textContent = text;
      el.title = "live ℓ1 violation of the level (its own units)";
    }
  }
}
