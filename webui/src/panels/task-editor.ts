/** The task editor under the stack: the palette of task types (GET /api/task-types), the form
 *  of a new task (generated from its type's JSON schema), or the parameters of the selected
 *  task. Add, apply and remove go through the REST API; the form shows what is in force. */
import { api, type StackDocument, type TaskSpec, type TaskType } from "../api";
import { $, button, h } from "../dom";
import type { Editor } from "../edits";
import { buildForm, type FormView } from "../form";
import { changedValues, formFields, parseForm, type Field, type JsonSchema } from "../schema-form";
import { findTask, taskSpec, uniqueTaskName } from "../stack";
import type { Store } from "../store";
import { newTaskDefaults, suggestions } from "../task-defaults";

export class TaskEditor {
  private form: FormView | null = null;
  private shown = "";
  private shownSel = "";
  /** a line for the next form built (the outcome of the last apply) */
  private note: { text: string; ok: boolean } | null = null;

  constructor(
    private readonly store: Store,
    private readonly editor: Editor,
  ) {
    store.on(["taskTypes"], (s) => this.palette(s.taskTypes));
    store.on(["selection", "view", "taskTypes"], () => this.render());
  }

  private palette(types: TaskType[] | null): void {
    const el = $("task-palette");
    if (!types) {
      el.textContent = "loading the task types…";
      return;
    }
    el.replaceChildren(
      ...types.map((t) =>
        button(t.type.replace(/_/g, " "), `add a ${t.type} task: ${t.description.replace(/``/g, "")}`, `palette-${t.type}`, () =>
          this.store.set({ selection: { kind: "new", type: t.type } }),
        ),
      ),
    );
  }

  private typeOf(type: string): TaskType | undefined {
    return this.store.state.taskTypes?.find((t) => t.type === type);
  }

  private render(): void {
    const s = this.store.state;
    const sel = s.selection;
    const d = s.view?.document ?? null;
    const body = $("task-editor");
    if (sel?.kind === "task" && d && !findTask(d, sel.name)) {
      this.store.set({ selection: null }); // it went (removed here or elsewhere)
      return;
    }
    // what the form shows: a new task form stays as typed; a task's form follows the document
    // unless something was typed into it
    const spec = sel?.kind === "task" && d ? taskSpec(d, sel.name) : null;
    const selKey = JSON.stringify(sel);
    const key = JSON.stringify([sel, spec, sel?.kind === "new" ? d?.levels.map((l) => l.name) : null, !!s.taskTypes]);
    if (key === this.shown) return;
    if (selKey === this.shownSel && this.form?.dirty()) return; // keep what is being typed
    this.shown = key;
    this.shownSel = selKey;
    this.form = null;
    if (!sel || !d || !s.taskTypes) {
      body.replaceChildren();
      return;
    }
    if (sel.kind === "new") body.replaceChildren(this.newTaskForm(sel.type, d));
    else if (spec) body.replaceChildren(this.paramsForm(spec, d));
    body.scrollTop = 0;
  }

  private rebuild(): void {
    this.form = null;
    this.shown = "";
    this.render();
  }

  private fieldsOf(type: string): Field[] {
    const t = this.typeOf(type);
    return t ? formFields(t.json_schema as JsonSchema) : [];
  }

  private newTaskForm(type: string, d: StackDocument): HTMLElement {
    const t = this.typeOf(type);
    const fields = this.fieldsOf(type);
    const defaults = t ? newTaskDefaults(type, t.json_schema as JsonSchema, d) : {};
    const form = buildForm(fields, defaults, "param-", (k) => suggestions(d, k));
    this.form = form;
    const name = h("input", { type: "text", "data-testid": "new-task-name", value: uniqueTaskName(d, type) });
    const level = h(
      "select",
      { "data-testid": "new-task-level" },
      ...d.levels.map((l, k) => h("option", { value: k }, k === 0 ? `0 · hard · ${l.name}` : `${k} · ${l.name}`)),
    );
    level.value = String(Math.max(1, d.levels.length - 1)); // the lowest level: least disruptive
    const msg = h("div", { class: "form-error", "data-testid": "new-task-error" });
    const add = button("Add task", "add it to the chosen level (POST /api/stack/tasks)", "add-task", async () => {
      const { values, errors } = parseForm(fields, form.read());
      if (errors.length) return void (msg.textContent = errors.join("; "));
      const task = { name: name.value.trim(), type, ...values };
      const ok = await this.editor.stack(`add ${task.name}`, () => api.addTask(Number(level.value), task));
      if (ok) this.store.set({ selection: { kind: "task", name: task.name } });
      else msg.textContent = "refused by the server (see the message above)";
    });
    return h(
      "div",
      { class: "task-form", "data-testid": "new-task" },
      h("div", { class: "form-head" }, h("b", {}, `New ${type} task`), button("×", "close", "close-editor", () => this.store.set({ selection: null }))),
      h("p", { class: "hint" }, (t?.description ?? "").replace(/``/g, "")),
      h("div", { class: "fields" },
        h("label", { class: "field required" }, h("span", { class: "field-name" }, "Name"), name),
        h("label", { class: "field" }, h("span", { class: "field-name" }, "Level"), level)),
      form.el,
      msg,
      h("div", { class: "form-actions" }, add),
    );
  }

  private paramsForm(spec: TaskSpec, d: StackDocument): HTMLElement {
    const fields = this.fieldsOf(spec.type);
    const values = spec as unknown as Record<string, unknown>;
    const form = buildForm(fields, values, `param-${spec.name}-`, (k) => suggestions(d, k));
    this.form = form;
    const msg = h("div", { class: this.note?.ok ? "form-note" : "form-error", "data-testid": `params-note-${spec.name}` }, this.note?.text ?? "");
    this.note = null;
    const apply = button("Apply", "send the changed fields (PATCH /api/stack/tasks/{name})", `apply-params-${spec.name}`, async () => {
      const { values: parsed, errors } = parseForm(fields, form.read());
      if (errors.length) return void (msg.textContent = errors.join("; "));
      const changed = changedValues(parsed, values);
      if (!Object.keys(changed).length) return void (msg.textContent = "nothing changed");
      const name = spec.name;
      const onlyTarget = spec.type === "frame_position" && Object.keys(changed).length === 1 && "target" in changed;
      const ok = await this.editor.stack(
        `${Object.keys(changed).join(", ")} of ${name}`,
        () => (onlyTarget ? api.putTarget(name, changed.target as [number, number, number]) : api.patchTask(name, { parameters: changed })),
        { busy: `task:${name}` },
      );
      // the form shows what is in force now: the reply, or the task as it was
      this.note = ok
        ? { text: `applied: ${Object.keys(changed).join(", ")}`, ok: true }
        : { text: "refused by the server (see the message above); the task is as it was", ok: false };
      this.rebuild();
    });
    const [li] = findTask(d, spec.name) ?? [0];
    return h(
      "div",
      { class: "task-form", "data-testid": `task-params-${spec.name}` },
      h("div", { class: "form-head" },
        h("b", {}, spec.name),
        h("span", { class: "hint" }, ` ${spec.type} · level ${li}${spec.enabled === false ? " · switched off" : ""}`),
        button("×", "close", "close-editor", () => this.store.set({ selection: null }))),
      form.el,
      msg,
      h("div", { class: "form-actions" }, apply),
    );
  }
}
