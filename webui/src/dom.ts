/** Small DOM helpers: every panel builds its elements with these. */

export const $ = <T extends HTMLElement = HTMLElement>(id: string): T => {
  const el = document.getElementById(id);
  if (!el) throw new Error(`#${id} missing from index.html`);
  return el as T;
};

type Attrs = Record<string, string | number | boolean | undefined | null>;

/** `h("button", {class: "x", "data-testid": "y"}, "text", child)`; attributes with a value of
 *  false, null or undefined are left out. */
export function h<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attrs: Attrs = {},
  ...children: (Node | string | null | undefined | false)[]
): HTMLElementTagNameMap[K] {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    el.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children) if (c !== null && c !== undefined && c !== false) el.append(c);
  return el;
}

export function button(label: string, title: string, testid: string, onClick: () => void, enabled = true, cls = ""): HTMLButtonElement {
  const b = h("button", { type: "button", title, "aria-label": title, "data-testid": testid, class: cls || undefined }, label);
  b.disabled = !enabled;
  b.addEventListener("click", (e) => {
    e.stopPropagation();
    onClick();
  });
  return b;
}

export function option(value: string, label = value, title?: string): HTMLOptionElement {
  const o = h("option", { value, title }, label);
  return o;
}

/** Replace a select's options, keeping its value when it is still offered. */
export function setOptions(sel: HTMLSelectElement, values: readonly string[]): void {
  const now = [...sel.options].map((o) => o.value);
  if (now.length === values.length && now.every((v, i) => v === values[i])) return;
  const keep = sel.value;
  sel.replaceChildren(...values.map((v) => option(v)));
  if (values.includes(keep)) sel.value = keep;
}

/** A number in a short readable form (violations, γ). */
export function fmt(v: number): string {
  if (v === 0) return "0";
  return Math.abs(v) < 1e-3 || Math.abs(v) >= 1e4 ? v.toExponential(1) : String(Number(v.toPrecision(3)));
}

/** Keep the field being typed into across a re-render of `root`: returns a function that puts
 *  the focus (and the caret) back on the element with the same data-testid. */
export function keepFocus(root: HTMLElement): () => void {
  const f = document.activeElement as HTMLInputElement | null;
  if (!f || !root.contains(f) || !f.dataset.testid) return () => undefined;
  const id = f.dataset.testid;
  const value = f.value;
  return () => {
    const el = root.querySelector<HTMLInputElement>(`[data-testid="${CSS.escape(id)}"]`);
    if (!el) return;
    el.focus();
    if (el.value !== value && el.tagName === "INPUT") el.value = value;
  };
}
