/** Robot A's solver: method, regularisation, QP backend (the lists from GET /api/solver/options),
 *  rate bound and control period; what the last step reported. */
import type { SolverUpdate } from "../api";
import { $, setOptions } from "../dom";
import type { Editor } from "../edits";
import type { Store } from "../store";
import { VERIFICATION_TITLE, verificationText } from "../verification";
import { stepBadge } from "../step-status";
import { angular, sig } from "../format";

export class SolverPanel {
  /** the field whose edit the server just answered: it is overwritten even with the focus */
  private answered: string | null = null;

  constructor(
    private readonly store: Store,
    private readonly editor: Editor,
    private readonly error: (err: unknown) => void,
  ) {
    store.on(["options"], (s) => {
      if (!s.options) return;
      setOptions($("method"), s.options.methods);
      setOptions($("regularization"), s.options.regularizations);
      setOptions($("qp-backend"), s.options.qp_backends);
      this.render();
    });
    store.on(["solver"], () => this.render());
    store.on(["last"], () => this.status());
    const select = (id: string, field: keyof SolverUpdate) =>
      $<HTMLSelectElement>(id).addEventListener("change", (e) =>
        this.send(id, `${field} ${(e.target as HTMLSelectElement).value}`, { [field]: (e.target as HTMLSelectElement).value }),
      );
    select("method", "method");
    select("regularization", "regularization");
    select("qp-backend", "qp_backend");
    $<HTMLInputElement>("rate-bound").addEventListener("change", (e) => {
      const text = (e.target as HTMLInputElement).value.trim();
      const v = text === "" ? null : Number(text);
      if (v !== null && !Number.isFinite(v)) return this.refuse(`rate bound: not a number: '${text}'`);
      this.send("rate-bound", `rate bound ${text || "off"}`, { rate_bound: v });
    });
    $<HTMLInputElement>("ts").addEventListener("change", (e) => {
      const v = Number((e.target as HTMLInputElement).value);
      if (!Number.isFinite(v)) return this.refuse("ts: not a number");
      this.send("ts", `ts ${v}`, { ts: v });
    });
    for (const id of ["rate-bound", "ts"])
      $(id).addEventListener("keydown", (e) => (e as KeyboardEvent).key === "Enter" && (e.target as HTMLElement).blur());
  }

  private refuse(msg: string): void {
    this.error(new Error(msg));
    this.answered = null;
    this.render(true);
  }

  private send(field: string, label: string, fields: SolverUpdate): void {
    void this.editor.solver(label, fields).then(() => {
      this.answered = field;
      this.render(); // accepted or not: show what is in force
      this.answered = null;
    });
  }

  /** A focused field keeps what is being typed, unless its own edit was just answered. */
  private render(all = false): void {
    const s = this.store.state.solver;
    if (!s) return;
    const set = (id: string, v: string) => {
      const el = $<HTMLInputElement | HTMLSelectElement>(id);
      if (all || id === this.answered || document.activeElement !== el) el.value = v;
    };
    set("method", s.method);
    set("regularization", s.regularization);
    set("qp-backend", s.qp_backend);
    // 3 significant digits (1.05, not 1.0471975511965976): the exact value is in the tooltip
    set("rate-bound", s.rate_bound == null ? "" : sig(s.rate_bound));
    $("rate-bound").title = s.rate_bound == null ? "off" : `${angular(s.rate_bound, "rad/s²")}; exactly ${s.rate_bound}`;
    set("ts", String(s.ts));
    $("solver-active").textContent = `${s.method} · ${s.regularization} · ${s.qp_backend}`;
  }

  private status(): void {
    const m = this.store.state.last;
    if (!m) return;
    const status = $("solver-status");
    const badge = stepBadge("A", m);
    if (status.textContent !== badge.text) status.textContent = badge.text;
    if (status.title !== badge.title) status.title = badge.title;
    status.className = badge.cls;
    // the bare word (verified, corrected, slp_fallback) fits the bar uncut; the tooltip says more
    const ver = m.verification ?? "no check";
    if ($("verification").textContent !== ver) $("verification").textContent = ver;
    $("verification").className = "pill";
    $("verification").title = `${verificationText(m.verification)} — ${VERIFICATION_TITLE}`;
    const rt = m.realtime_factor == null ? "–" : `${m.realtime_factor.toFixed(2)}×`;
    if ($("realtime").textContent !== rt) $("realtime").textContent = rt;
    $("realtime").className = "pill";
  }
}
