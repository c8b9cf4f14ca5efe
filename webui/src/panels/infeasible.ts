/** Infeasibility explained: the hard rows that cannot hold together (from a refused edit's
 *  `conflict`, or a failed step), by task; their chips are marked by the stack panel. */
import { $, h } from "../dom";
import type { ConflictRow } from "../api";
import { conflictByTask, rowMeaning, taskSpec } from "../stack";
import type { Store } from "../store";

export class InfeasiblePanel {
  constructor(private readonly store: Store) {
    const el = $("infeasible-rows");
    $("infeasible-close").addEventListener("click", () => store.set({ conflict: null }));
    store.on(["conflict"], (s) => {
      const c = s.conflict;
      el.hidden = c === null;
      if (!c) return;
      const byTask = conflictByTask(c.rows);
      $("infeasible-title").textContent =
        c.source === "edit" ? "Refused: the hard level would be infeasible" : "A step failed: the hard level is infeasible";
      $("infeasible-text").textContent =
        c.source === "edit"
          ? "These hard rows cannot all hold at the current state, so the edit was not made; the stack in force is unchanged."
          : "The robot brakes within its rate bound until a step succeeds again.";
      const list = $("infeasible-list");
      const doc = s.view?.document;
      list.replaceChildren(
        ...[...byTask].map(([task, rows]) => {
          const spec = doc ? taskSpec(doc, task) : null;
          const what = rows.map((r) => { const m = rowMeaning(spec, r, s.last?.joints); return m ? `${r} (${m})` : String(r); });
          const why = conflictMessages(c.rows, task);
          return h("li", { "data-task": task }, h("b", {}, task), ` ${rows.length > 1 ? "rows" : "row"} ${what.join(", ")}`,
            ...why.map((m) => h("div", { class: "conflict-why" }, m)));
        }),
      );
      if (!byTask.size) list.replaceChildren(h("li", {}, c.message));
      el.title = c.message;
    });
  }
}

/** The server's words for a task's part in a conflict (each once), e.g.
 *  "position_limits[left_joint4]: lower 1.5 > upper 1.0". */
export function conflictMessages(rows: readonly ConflictRow[], task: string): string[] {
  return [...new Set(rows.filter((r) => r.task === task && r.message).map((r) => r.message as string))];
}
