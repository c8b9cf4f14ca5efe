/** The failure counter beside robot A's status badge and, on a click, its list: the counts
 *  per span, status and fallback, and the last failures with their time and message. The
 *  counter is built here (after the status group of the bar), so index.html stays as it is. */
import { $, h } from "../dom";
import { failureCounter, failureRows, failureSummary } from "../failures";
import type { Store } from "../store";

export class FailuresPanel {
  private readonly counter: HTMLButtonElement;
  private readonly list: HTMLDivElement;
  private shown = "";

  constructor(store: Store) {
    this.counter = h("button", { type: "button", class: "failures", "data-testid": "failure-count", "aria-expanded": "false" }, "failures –");
    this.list = h("div", { class: "failure-list", "data-testid": "failure-list", role: "dialog", "aria-label": "failed steps" });
    this.list.hidden = true;
    const wrap = h("span", { class: "failures-wrap" }, this.counter, this.list);
    const status = $("solver-status").closest(".a-status") ?? $("solver-status");
    status.after(wrap);
    this.counter.addEventListener("click", () => {
      this.list.hidden = !this.list.hidden;
      this.counter.setAttribute("aria-expanded", String(!this.list.hidden));
      this.shown = "";
      this.render(store);
    });
    store.on(["last"], () => this.render(store));
  }

  private render(store: Store): void {
    const report = store.state.last?.failure_counts ?? null;
    const c = failureCounter(report);
    if (this.counter.textContent !== c.text) this.counter.textContent = c.text;
    this.counter.title = c.title;
    this.counter.className = c.cls;
    if (this.list.hidden || !report) return;
    const key = JSON.stringify([report.recent.length ? report.recent[report.recent.length - 1] : null, failureSummary(report)]);
    if (key === this.shown) return; // redrawn only when something changed (30 messages/s)
    this.shown = key;
    const rows = failureRows(report);
    this.list.replaceChildren(
      ...failureSummary(report).map((line) => h("div", { class: "failure-span" }, line)),
      rows.length
        ? h("ol", { class: "failure-rows" }, ...rows.map((r) =>
            h("li", { "data-testid": "failure-row" },
              h("b", {}, `${r.time} `), h("span", { class: "hint" }, `${r.at} · ${r.fallback}`),
              h("div", { class: "failure-message" }, r.message))))
        : h("div", { class: "hint" }, "no failure since the preset was loaded"),
    );
  }
}
