/**
 * Pointer-based drag and drop (mouse, pen, touch). Not HTML5 drag and drop: Chromium drops
 * HTML5 drags above cross-origin iframes (the Viser scene is one), and pointer capture keeps
 * the drag alive over the iframe. Esc cancels a drag.
 */
export interface Payload {
  kind: "task" | "level";
  id: string;
}

type DropHandler = (p: Payload, under: Element) => void;
type Accepts = (p: Payload) => boolean;

const targets = new WeakMap<Element, { accepts: Accepts; drop: DropHandler }>();
const THRESHOLD = 4; // [px] before a press becomes a drag

export function dropTarget(el: HTMLElement, accepts: Accepts, drop: DropHandler): void {
  el.dataset.drop = "";
  targets.set(el, { accepts, drop });
}

function targetAt(x: number, y: number, p: Payload): { el: Element; under: Element } | null {
  const under = document.elementFromPoint(x, y);
  let el: Element | null = under?.closest("[data-drop]") ?? null;
  while (el) {
    const t = targets.get(el);
    if (t?.accepts(p)) return { el, under: under! };
    el = el.parentElement?.closest("[data-drop]") ?? null;
  }
  return null;
}

export function draggable(handle: HTMLElement, item: HTMLElement, payload: Payload): void {
  handle.classList.add("drag-handle");
  handle.addEventListener("pointerdown", (down) => {
    if (down.button !== 0) return;
    const tgt = down.target as HTMLElement;
    if (tgt.closest("button, input, select, textarea, a")) return;
    down.stopPropagation();
    const id = down.pointerId;
    let ghost: HTMLElement | null = null;
    let over: Element | null = null;
    const dx = down.clientX - item.getBoundingClientRect().left;
    const dy = down.clientY - item.getBoundingClientRect().top;

    const setOver = (el: Element | null) => {
      if (over === el) return;
      over?.classList.remove("over");
      over = el;
      over?.classList.add("over");
    };
    const move = (e: PointerEvent) => {
      if (e.pointerId !== id) return;
      if (!ghost) {
        if (Math.hypot(e.clientX - down.clientX, e.clientY - down.clientY) < THRESHOLD) return;
        ghost = item.cloneNode(true) as HTMLElement;
        ghost.classList.add("drag-ghost");
        ghost.removeAttribute("data-testid");
        ghost.querySelectorAll("[data-testid]").forEach((n) => n.removeAttribute("data-testid"));
        ghost.style.width = `${item.getBoundingClientRect().width}px`;
        document.body.appendChild(ghost);
        item.classList.add("dragging");
        document.body.classList.add("drag-active");
        try {
          handle.setPointerCapture(id);
        } catch {
          /* synthetic pointer */
        }
      }
      e.preventDefault();
      ghost.style.transform = `translate(${e.clientX - dx}px, ${e.clientY - dy}px)`;
      autoScroll(item, e.clientY);
      setOver(targetAt(e.clientX, e.clientY, payload)?.el ?? null);
    };
    const finish = (e: PointerEvent | null) => {
      document.removeEventListener("pointermove", move, true);
      document.removeEventListener("pointerup", up, true);
      document.removeEventListener("pointercancel", cancel, true);
      document.removeEventListener("keydown", key, true);
      const hit = e && ghost ? targetAt(e.clientX, e.clientY, payload) : null;
      ghost?.remove();
      setOver(null);
      item.classList.remove("dragging");
      document.body.classList.remove("drag-active");
      if (hit) targets.get(hit.el)!.drop(payload, hit.under);
    };
    const up = (e: PointerEvent) => e.pointerId === id && finish(e);
    const cancel = (e: PointerEvent) => e.pointerId === id && finish(null);
    const key = (e: KeyboardEvent) => e.key === "Escape" && finish(null);
    document.addEventListener("pointermove", move, true);
    document.addEventListener("pointerup", up, true);
    document.addEventListener("pointercancel", cancel, true);
    document.addEventListener("keydown", key, true);
  });
}

/** Scroll the panel holding `item` when the pointer nears its top or bottom edge. */
function autoScroll(item: HTMLElement, y: number): void {
  const box = item.closest<HTMLElement>("[data-scroll]");
  if (!box) return;
  const r = box.getBoundingClientRect();
  const edge = 36;
  if (y < r.top + edge) box.scrollTop -= 12;
  else if (y > r.bottom - edge) box.scrollTop += 12;
}
