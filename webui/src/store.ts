/** The page's state, one object, and who wants to hear which part of it changed. */
import type {
  ConflictRow,
  GhostState,
  PresetList,
  SolverOptions,
  SolverSettings,
  StackView,
  TaskType,
} from "./api";
import type { TelemetryMessage } from "./telemetry-message";

export type Selection = { kind: "task"; name: string } | { kind: "new"; type: string } | null;

/** Hard rows that cannot hold together, from a refused edit or a failed step. */
export interface Conflict {
  source: "edit" | "step";
  message: string;
  rows: ConflictRow[];
}

export interface PageState {
  view: StackView | null;
  solver: SolverSettings | null;
  options: SolverOptions | null;
  presets: PresetList | null;
  taskTypes: TaskType[] | null;
  ghost: GhostState | null;
  last: TelemetryMessage | null;
  serverUp: boolean;
  wsOpen: boolean;
  viserUrl: string | null | undefined;
  /** what an edit in flight touches ("task:<name>", "level:<k>"), shown as pending */
  busy: ReadonlySet<string>;
  conflict: Conflict | null;
  selection: Selection;
}

type Key = keyof PageState;
type Listener = (s: PageState) => void;

export class Store {
  readonly state: PageState = {
    view: null,
    solver: null,
    options: null,
    presets: null,
    taskTypes: null,
    ghost: null,
    last: null,
    serverUp: true,
    wsOpen: false,
    viserUrl: undefined,
    busy: new Set(),
    conflict: null,
    selection: null,
  };
  private listeners: { keys: ReadonlySet<Key>; fn: Listener }[] = [];

  set(patch: Partial<PageState>): void {
    const changed = new Set<Key>();
    for (const k of Object.keys(patch) as Key[]) {
      if (this.state[k] !== patch[k]) changed.add(k);
    }
    if (!changed.size) return;
    Object.assign(this.state, patch);
    for (const l of this.listeners) if ([...changed].some((k) => l.keys.has(k))) l.fn(this.state);
  }

  /** Call `fn` whenever one of `keys` changes (and once now). */
  on(keys: Key[], fn: Listener): void {
    this.listeners.push({ keys: new Set(keys), fn });
    fn(this.state);
  }

  /** Mark `key` pending while `work` runs. */
  async pending<T>(key: string | undefined, work: () => Promise<T>): Promise<T> {
    if (!key) return work();
    this.set({ busy: new Set([...this.state.busy, key]) });
    try {
      return await work();
    } finally {
      const next = new Set(this.state.busy);
      next.delete(key);
      this.set({ busy: next });
    }
  }
}
