/** The task editor under the stack: the palette of task types (GET /api/task-types), the form
 *  of a new task (generated from its type's JSON schema), or the parameters of the selected
 *  task. Add, apply and remove go through the REST API; the form shows what is in force. Frame
 *  fields list the robot's frames and a pose target starts where its frame is now (GET
 *  /api/robot/frames). */
import { api, type FramePose, type StackDocument, type TaskSpec, type TaskType } from "../api";
import { $, button, h } from "../dom";
import type { Editor } from "../edits";
import { buildForm, isFrameField, type FormView } from "../form";
import { POSE_TARGET, targetFromPose } from "../pose-target";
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
  /** the robot's frames (null until read), read again when the stack names another robot */
  private frames: string[] | null = null;
  private framesOf: string | null = null;

  constructor(
    private readonly store: Store,
    private readonly editor: Editor,
  ) {
    store.on(["taskTypes"], (s) => this.palette(s.taskTypes));
    store.on(["selection", "view", "taskTypes"], () => this.render());
    store.on(["view", "last"], (st) => {
      const robot = `${st.view?.document.robot ?? ""}@${st.last?.generation ?? ""}`;
      if (st.view && st.last && robot !== this.framesOf) {
        this.framesOf = robot;
        void api.robotFrames().then((r) => {
          this.frames = r.frames.map((f) => f.name);
          if (!this.form?.dirty()) this.rebuild();
        }, () => (this.framesOf = null));
      }
    });
  }

  /** Fill field `key` ("target") of `form` from the current pose of its frame, unless typed. */
  private async fillFromPose(form: FormView, type: string, force = false): Promise<void> {
    if (!POSE_TARGET[type] || (!force && form.touched("target"))) return;
    let poses: FramePose[];
    try {
      poses = (await api.robotFrames()).frames;
    } catch {
      return;
    }
    const frame = String(form.read().frame ?? "");
    const target = targetFromPose(type, frame, poses);
    if (target && this.form === form && (force || !form.touched("target"))) form.set("target", target);
  }

  /** "current pose": the target where the frame is now (pose targets only). */
  private poseButton(form: FormView, type: string, testid: string): HTMLElement[] {
    if (!POSE_TARGET[type]) return [];
    return [button("⌖ current pose", "set the target to where the frame is now", testid, () => void this.fillFromPose(form, type, true))];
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
    // the task's level too: after a move the form names the level it is in now
    const at = sel?.kind === "task" && d ? findTask(d, sel.name) : null;
    const where = at && d ? [at[0], d.levels[at[0]]?.name] : null;
    const key = JSON.stringify([sel, spec, where, sel?.kind === "new" ? d?.levels.map((l) => l.name) : null, !!s.taskTypes, this.frames]);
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
    const form = buildForm(fields, defaults, "param-", (k) => suggestions(d, k), this.frames);
    this.form = form;
    void this.fillFromPose(form, type);
    form.el.addEventListener("change", (e) => {
      const key = (e.target as HTMLElement).dataset.testid?.slice("param-".length) ?? "";
      if (isFrameField(key)) void this.fillFromPose(form, type);
    });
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
      h("div", { class: "form-actions" }, ...this.poseButton(form, type, "target-from-pose"), add),
    );
  }

  private paramsForm(spec: TaskSpec, d: StackDocument): HTMLElement {
    const fields = this.fieldsOf(spec.type);
    const values = spec as unknown as Record<string, unknown>;
    const form = buildForm(fields, values, `param-${spec.name}-`, (k) => suggestions(d, k), this.frames);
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
    const levelName = d.levels[li]?.name ?? "";
    return h(
      "div",
      { class: "task-form", "data-testid": `task-params-${spec.name}` },
      h("div", { class: "form-head" },
        h("b", {}, spec.name),
        h("span", { class: "hint", "data-testid": `task-level-${spec.name}` }, ` ${spec.type} · level ${li}${li === 0 ? " (hard)" : ""} · ${levelName}${spec.enabled === false ? " · switched off" : ""}`),
        button("×", "close", "close-editor", () => this.store.set({ selection: null }))),
      form.el,
      msg,
      h("div", { class: "form-actions" }, ...this.poseButton(form, spec.type, `target-from-pose-${spec.name}`), apply),
    );
  }
}
