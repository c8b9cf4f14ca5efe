/** The inputs of a generated form (schema-form.ts says which); `read()` returns what they hold. */
import { h } from "./dom";
import { formatValue, type Field, type Raw } from "./schema-form";

export interface FormView {
  el: HTMLElement;
  read(): Record<string, Raw>;
  /** something was typed since the form was built */
  dirty(): boolean;
  /** something was typed into field `key` */
  touched(key: string): boolean;
  /** put `value` into field `key` (a vector's parts, a text) as if the form were built with it */
  set(key: string, value: unknown): void;
}

/** A field that names a frame of the robot (frame, frame_a, frame_b). */
export const isFrameField = (key: string): boolean => /^frame(_|$)/.test(key);

/** `idPrefix`: data-testid of each input is `${idPrefix}${key}` (vector parts: `…-<i>`). */
/** `frames`: the robot's frames; a frame field is then a list of them (and of its value). */
export function buildForm(
  fields: Field[],
  values: Record<string, unknown>,
  idPrefix: string,
  suggest: (key: string) => string[],
  frames: readonly string[] | null = null,
): FormView {
  const readers: Record<string, () => Raw> = {};
  const writers: Record<string, (raw: Raw) => void> = {};
  const touched = new Set<string>();
  let dirty = false;
  const rows = fields.map((f) => {
    const raw = formatValue(f, values[f.key]);
    const id = `${idPrefix}${f.key}`;
    let input: HTMLElement;
    const k = f.kind;
    if (k.kind === "boolean") {
      const cb = h("input", { type: "checkbox", "data-testid": id });
      cb.checked = raw === true;
      readers[f.key] = () => cb.checked;
      input = cb;
    } else if (k.kind === "enum") {
      const sel = h("select", { "data-testid": id }, ...(f.nullable ? [h("option", { value: "" }, "(default)")] : []), ...k.values.map((v) => h("option", { value: v }, v)));
      sel.value = String(raw);
      readers[f.key] = () => sel.value;
      input = sel;
    } else if (k.kind === "vector") {
      const parts = (raw as string[]).map((v, i) => {
        const inp = h("input", { type: "number", step: "any", "data-testid": `${id}-${i}`, "aria-label": `${f.title} ${i}` });
        inp.value = v;
        return inp;
      });
      readers[f.key] = () => parts.map((p) => p.value);
      writers[f.key] = (r) => (r as string[]).forEach((v, i) => parts[i] && (parts[i].value = v));
      input = h("span", { class: "vector", "data-testid": id }, ...parts);
    } else if (k.kind === "choices") {
      const chosen = new Set(raw as string[]);
      const boxes = k.values.map((v) => {
        const cb = h("input", { type: "checkbox", value: v, "data-testid": `${id}-${v}` });
        cb.checked = chosen.has(v);
        return h("label", { class: "choice" }, cb, v);
      });
      readers[f.key] = () => boxes.map((b) => b.querySelector("input")!).filter((c) => c.checked).map((c) => c.value);
      input = h("span", { class: "choices", "data-testid": id }, ...boxes);
    } else if (k.kind === "text" && frames?.length && isFrameField(f.key)) {
      // the robot's frames as a list: the ones the stack uses first, then the others
      const used = suggest(f.key);
      const names = [...new Set([...(raw === "" ? [] : [String(raw)]), ...used, ...frames])];
      const sel = h("select", { "data-testid": id }, ...names.map((v) => h("option", { value: v }, v)));
      sel.value = String(raw || names[0] || "");
      readers[f.key] = () => sel.value;
      writers[f.key] = (r) => (sel.value = String(r));
      input = sel;
    } else {
      const numeric = k.kind === "number";
      const listId = `${id}-list`;
      const opts = k.kind === "text" ? suggest(f.key) : [];
      const inp = h("input", {
        type: numeric ? "number" : "text",
        step: numeric ? "any" : undefined,
        "data-testid": id,
        list: opts.length ? listId : undefined,
        placeholder: f.nullable ? "default" : k.kind === "numbers" || k.kind === "number-or-numbers" || k.kind === "strings" ? "comma-separated" : undefined,
      });
      inp.value = String(raw);
      readers[f.key] = () => inp.value;
      writers[f.key] = (r) => (inp.value = String(r));
      input = opts.length ? h("span", {}, inp, h("datalist", { id: listId }, ...opts.map((o) => h("option", { value: o })))) : inp;
    }
    const wide = k.kind === "vector" && k.length > 2;
    input.addEventListener("input", () => touched.add(f.key));
    input.addEventListener("change", () => touched.add(f.key));
    const label = h("label", { class: `field${f.required ? " required" : ""}${wide ? " wide" : ""}`, title: f.key }, h("span", { class: "field-name" }, f.title), input);
    return label;
  });
  const el = h("div", { class: "fields" }, ...rows);
  el.addEventListener("input", () => (dirty = true));
  el.addEventListener("change", () => (dirty = true));
  return {
    el,
    read: () => Object.fromEntries(Object.entries(readers).map(([k, r]) => [k, r()])),
    dirty: () => dirty,
    touched: (key) => touched.has(key),
    set: (key, value) => {
      const f = fields.find((x) => x.key === key);
      if (f && writers[key]) writers[key](formatValue(f, value));
    },
  };
}
