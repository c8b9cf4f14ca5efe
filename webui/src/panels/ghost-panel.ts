/** Robot B, the ghost: a second simulated robot running another method on the same stack. On
 *  and off, its solver (method, regularisation, γ, QP backend), and sync onto robot A. */
import { api, type GhostRequest, type Method, type QPBackend, type Regularization } from "../api";
import { $, setOptions } from "../dom";
import type { Store } from "../store";
import { stepBadge } from "../step-status";

export class GhostPanel {
  constructor(
    private readonly store: Store,
    private readonly error: (err: unknown) => void,
  ) {
    store.on(["options"], (s) => {
      if (!s.options) return;
      setOptions($("ghost-method"), s.options.methods);
      setOptions($("ghost-regularization"), s.options.regularizations);
      setOptions($("ghost-qp-backend"), s.options.qp_backends);
      this.render();
    });
    store.on(["options", "solver", "ghost"], (s) => {
      if (s.options && s.solver && s.ghost && !s.ghost.on && !this.touched) this.suggest();
    });
    store.on(["ghost"], () => this.render());
    // another page may switch it: the stream says whether it runs
    store.on(["last"], (s) => {
      const on = s.last?.ghost !== undefined;
      if (s.ghost && s.ghost.on !== on && !this.busy && Date.now() - this.reloaded > 1000) void this.reload();
      const st = s.last?.ghost;
      const badge = st ? stepBadge("B", st) : null;
      const text = badge ? badge.text.slice(2) : "–";
      if ($("ghost-status").textContent !== text) {
        $("ghost-status").textContent = text;
        $("ghost-status").title = badge ? badge.title : "B: off";
      }
    });
    $("ghost-toggle").addEventListener("change", () => void this.apply(($("ghost-toggle") as HTMLInputElement).checked));
    for (const id of ["ghost-method", "ghost-regularization", "ghost-qp-backend", "ghost-gamma"])
      $(id).addEventListener("change", () => {
        this.touched = true;
        if (this.store.state.ghost?.on) void this.apply(true);
      });
    $("ghost-gamma").addEventListener("keydown", (e) => (e as KeyboardEvent).key === "Enter" && (e.target as HTMLElement).blur());
    $("ghost-sync").addEventListener("click", () =>
      void api.syncGhost().catch((err: unknown) => this.error(err)),
    );
  }

  private busy = false;
  /** the user chose B's settings: no more suggestions */
  private touched = false;
  private reloaded = 0;

  /** Until the user picks B's solver: A's settings with another method (SLP, the reference,
   *  unless A runs it), so that switching B on compares something. */
  private suggest(): void {
    const a = this.store.state.solver!;
    const methods = this.store.state.options?.methods ?? [];
    const other = a.method !== "slp" ? "slp" : methods.find((m) => m !== a.method);
    if (other && methods.includes(other)) $<HTMLSelectElement>("ghost-method").value = other;
    $<HTMLSelectElement>("ghost-regularization").value = a.regularization;
    $<HTMLSelectElement>("ghost-qp-backend").value = a.qp_backend;
  }

  async reload(): Promise<void> {
    this.reloaded = Date.now();
    try {
      this.store.set({ ghost: await api.ghost() });
    } catch {
      /* the health poll reports a server that is down */
    }
  }

  private request(): GhostRequest | string {
    const text = $<HTMLInputElement>("ghost-gamma").value.trim();
    const gamma = text === "" ? null : Number(text);
    if (gamma !== null && !(Number.isFinite(gamma) && gamma > 0)) return `ghost γ must be a number > 0, got '${text}'`;
    return {
      method: $<HTMLSelectElement>("ghost-method").value as Method,
      regularization: $<HTMLSelectElement>("ghost-regularization").value as Regularization,
      qp_backend: $<HTMLSelectElement>("ghost-qp-backend").value as QPBackend,
      gamma,
    };
  }

  private async apply(on: boolean): Promise<void> {
    const req = this.request();
    if (typeof req === "string") {
      this.error(new Error(req));
      this.render(true);
      return;
    }
    this.busy = true;
    $("ghost-panel").classList.add("pending");
    try {
      this.store.set({ ghost: on ? await api.putGhost(req) : await api.ghostOff() });
    } catch (err) {
      this.error(err);
      await this.reload();
      this.render(true);
    } finally {
      this.busy = false;
      $("ghost-panel").classList.remove("pending");
    }
  }

  private render(force = false): void {
    const g = this.store.state.ghost;
    if (!g) return;
    const toggle = $<HTMLInputElement>("ghost-toggle");
    toggle.checked = g.on;
    $("ghost-panel").classList.toggle("on", g.on);
    $("ghost-sync").toggleAttribute("disabled", !g.on);
    if (g.on || force) {
      const set = (id: string, v: string | null | undefined) => {
        const el = $<HTMLInputElement | HTMLSelectElement>(id);
        if (v !== undefined && v !== null && (force || document.activeElement !== el)) el.value = v;
      };
      set("ghost-method", g.method);
      set("ghost-regularization", g.regularization);
      set("ghost-qp-backend", g.qp_backend);
      const gam = $<HTMLInputElement>("ghost-gamma");
      if (force || document.activeElement !== gam) gam.value = g.gamma == null ? "" : String(g.gamma);
    }
    $("b-name").textContent = g.on ? `${g.method} · ${g.regularization}` : "off";
  }
}
