/** Every change of the stack or the solver goes through here: sent to the REST API, the reply
 *  taken as what is in force, a refusal shown with the server's message (and its conflict) and
 *  followed by a re-read, so that every input shows what is in force again. */
import { api, ApiError, type SolverUpdate, type StackView } from "./api";
import { History } from "./history";
import type { Messages } from "./panels/messages";
import type { Store } from "./store";

export class Editor {
  readonly history = new History();
  private refreshing: Promise<void> | null = null;
  /** edits in flight: the stream's version must not trigger a re-read meanwhile */
  inFlight = 0;

  constructor(
    private readonly store: Store,
    private readonly messages: Messages,
  ) {}

  /** Take a stack reply unless a newer one is already shown. */
  takeStack(v: StackView): void {
    const cur = this.store.state.view;
    if (cur && v.version < cur.version) return;
    this.store.set({ view: v });
  }

  /** Re-read the stack and the solver settings (one pair of requests at a time). */
  refresh(): Promise<void> {
    this.refreshing ??= (async () => {
      try {
        const [v, s] = await Promise.all([api.stack(), api.solver()]);
        this.store.set({ view: v, solver: s });
      } finally {
        this.refreshing = null;
      }
    })();
    return this.refreshing;
  }

  /** A stack edit; `busy` marks what it touches as pending until the reply. true: taken. */
  stack(label: string, request: () => Promise<StackView>, opts: { busy?: string; undoable?: boolean } = {}): Promise<boolean> {
    return this.enqueue(() => this.stackNow(label, request, opts));
  }

  private stackNow(label: string, request: () => Promise<StackView>, opts: { busy?: string; undoable?: boolean }): Promise<boolean> {
    return this.run(async () => {
      const before = this.store.state.view?.document;
      const reply = await this.store.pending(opts.busy, request);
      this.takeStack(reply);
      if (before && opts.undoable !== false) this.history.record(label, before, reply.document);
      return true;
    });
  }

  /** A solver edit (the settings live in the stack document: it is undoable too). */
  solver(label: string, fields: SolverUpdate): Promise<boolean> {
    return this.enqueue(() => this.run(async () => {
      const before = this.store.state.view?.document;
      const s = await api.putSolver(fields);
      const v = await api.stack();
      this.store.set({ solver: s });
      this.takeStack(v);
      if (before) this.history.record(label, before, v.document);
      return true;
    }));
  }

  /** Put the document in force before the last recorded edit back, whole. */
  undo(): Promise<boolean> {
    return this.enqueue(() => this.undoNewest());
  }

  private async undoNewest(): Promise<boolean> {
    const entry = this.history.peek();
    if (!entry) return false;
    const current = this.store.state.view?.document;
    const ok = await this.stackNow(`undo ${entry.label}`, () => api.putStack(entry.before), { undoable: false });
    if (ok) {
      if (current) this.history.undone(current);
      else this.history.drop();
      await this.refresh().catch(() => undefined); // the solver settings came back too
    }
    return ok;
  }

  /** Put the document the last undo replaced back, whole. */
  redo(): Promise<boolean> {
    return this.enqueue(() => this.redoNewest());
  }

  private async redoNewest(): Promise<boolean> {
    const entry = this.history.peekRedo();
    const current = this.store.state.view?.document;
    if (!entry || !current) return false;
    const ok = await this.stackNow(`redo ${entry.label}`, () => api.putStack(entry.before), { undoable: false });
    if (ok) {
      this.history.redone(current);
      await this.refresh().catch(() => undefined);
    }
    return ok;
  }

  /** Edits and undos run one after the other, in the order asked for: each starts from the
   *  reply of the one before (its undo entry records the document that reply put in force; an
   *  undo clicked while another is in flight undoes the edit before, not the same one again). */
  private enqueue(job: () => Promise<boolean>): Promise<boolean> {
    const next = this.queue.then(job, job);
    this.queue = next.catch(() => false);
    return next;
  }

  private queue: Promise<boolean> = Promise.resolve(true);

  private async run(work: () => Promise<boolean>): Promise<boolean> {
    if (!this.store.state.serverUp) {
      this.messages.error(new ApiError(0, "the server does not answer: the edit was not sent"));
      return false;
    }
    this.inFlight++;
    try {
      const ok = await work();
      this.messages.clear();
      if (this.store.state.conflict?.source === "edit") this.store.set({ conflict: null });
      return ok;
    } catch (err) {
      this.refused(err);
      await this.refresh().catch(() => undefined);
      return false;
    } finally {
      this.inFlight--;
    }
  }

  /** Show why: the server's message and, for an infeasible hard level, its conflicting rows. */
  refused(err: unknown): void {
    this.messages.error(err);
    if (err instanceof ApiError && err.conflict.length)
      this.store.set({ conflict: { source: "edit", message: err.reason, rows: err.conflict } });
  }
}
