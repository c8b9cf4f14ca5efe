/** Keyboard shortcuts of the page: Space pause/resume, S one step, Ctrl+Z undo, Ctrl+Shift+Z
 *  (or Ctrl+Y) redo, R reset, C reset the camera, ? help. A key typed into a field is the field's: no
 *  shortcut fires while an input, a select, a text area or an editable element has the focus.
 *  `shortcutOf` is the pure key → action table; `installShortcuts` wires it to the document. */

export type Action = "pause" | "step" | "undo" | "redo" | "reset" | "camera" | "help";

/** What the help panel lists, in this order. */
export const SHORTCUTS: readonly { keys: string; action: Action; what: string }[] = [
  { keys: "Space", action: "pause", what: "pause / resume the simulation" },
  { keys: "S", action: "step", what: "one control step (pauses)" },
  { keys: "Ctrl+Z", action: "undo", what: "undo this page's last stack edit" },
  { keys: "Ctrl+Shift+Z", action: "redo", what: "redo what was undone" },
  { keys: "R", action: "reset", what: "back to the start state" },
  { keys: "C", action: "camera", what: "frame the robot again (reset the camera)" },
  { keys: "?", action: "help", what: "this help" },
];

/** The parts of a KeyboardEvent the table reads. */
export interface KeyLike {
  key: string;
  ctrlKey?: boolean;
  metaKey?: boolean;
  shiftKey?: boolean;
  altKey?: boolean;
  repeat?: boolean;
}

/** The action of a key press, or null (a held key repeats nothing but undo and redo). */
export function shortcutOf(e: KeyLike): Action | null {
  if (e.altKey) return null;
  const key = e.key.length === 1 ? e.key.toLowerCase() : e.key;
  if (e.ctrlKey || e.metaKey) {
    if (key === "z") return e.shiftKey ? "redo" : "undo";
    if (key === "y" && !e.shiftKey) return "redo";
    return null;
  }
  if (e.repeat) return null;
  if (key === "?") return "help";
  if (e.shiftKey) return null;
  if (key === " " || e.key === "Spacebar") return "pause";
  if (key === "s") return "step";
  if (key === "r") return "reset";
  if (key === "c") return "camera";
  return null;
}

/** True when a key pressed now belongs to what has the focus (typing, choosing). */
export function isTypingTarget(el: Element | null): boolean {
  if (!el) return false;
  const tag = el.tagName;
  if (tag === "TEXTAREA" || tag === "SELECT") return true;
  if (tag === "INPUT") return true; // a text field takes every key, a checkbox or slider its own
  return (el as HTMLElement).isContentEditable === true;
}

/** Call `run(action)` for each shortcut pressed on `doc`, outside fields; returns the remover. */
export function installShortcuts(doc: Document, run: (a: Action) => void): () => void {
  const onKey = (e: KeyboardEvent) => {
    if (e.defaultPrevented || isTypingTarget(e.target as Element | null) || isTypingTarget(doc.activeElement)) return;
    if (doc.querySelector("dialog[open]")) return; // a dialog has the keyboard
    const action = shortcutOf(e);
    if (!action) return;
    // Space on a focused button would click it as well: the shortcut is the only effect
    e.preventDefault();
    run(action);
  };
  doc.addEventListener("keydown", onKey);
  return () => doc.removeEventListener("keydown", onKey);
}
