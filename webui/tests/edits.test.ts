import { afterEach, describe, expect, it, vi } from "vitest";
import type { StackDocument, StackView } from "../src/api";
import { Editor } from "../src/edits";
import type { Messages } from "../src/panels/messages";
import { Store } from "../src/store";

afterEach(() => vi.unstubAllGlobals());

const doc = (tasks: string[]): StackDocument =>
  ({ name: "s", levels: [{ name: "limits", tasks: [] }, { name: "a", tasks: tasks.map((name) => ({ name, type: "regularization" })) }] }) as unknown as StackDocument;
const view = (version: number, tasks: string[]): StackView => ({ version, document: doc(tasks), disabled: [], timeline: false });
const solver = { method: "wlp", regularization: "l1", qp_backend: "daqp", gamma: null, rate_bound: null, ts: 0.005, version: 1 };

/** A fake server: answers by method + path; records what was sent. */
function server(routes: Record<string, (body: unknown) => [number, unknown]>) {
  const sent: [string, unknown][] = [];
  vi.stubGlobal("fetch", vi.fn(async (path: string, init?: RequestInit) => {
    const key = `${init?.method} ${path}`;
    const body = init?.body ? JSON.parse(String(init.body)) : undefined;
    sent.push([key, body]);
    const route = routes[key];
    if (!route) return new Response(JSON.stringify({ message: `no route ${key}`, detail: [] }), { status: 404 });
    const [status, reply] = route(body);
    return new Response(JSON.stringify(reply), { status });
  }));
  return sent;
}

/** The fake server's POST /api/stack/tasks: the task added to the stack the store shows. */
function addTo(store: Store) {
  return (body: unknown): [number, unknown] => {
    const cur = store.state.view;
    const names = (cur?.document.levels[1].tasks ?? []).map((t) => t.name);
    return [200, view((cur?.version ?? 0) + 1, [...names, (body as { task: { name: string } }).task.name])];
  };
}

function setup(v: StackView) {
  const store = new Store();
  store.set({ view: v, solver: solver as never });
  const messages = { error: vi.fn(), clear: vi.fn() };
  return { store, messages, editor: new Editor(store, messages as unknown as Messages) };
}

describe("Editor: the server is the authority", () => {
  it("takes the reply as what is in force and records the document before it for undo", async () => {
    const { store, editor } = setup(view(1, ["x"]));
    server({ "DELETE /api/stack/tasks/x": () => [200, view(2, [])] });
    expect(await editor.stack("remove x", () => import("../src/api").then((m) => m.api.removeTask("x")))).toBe(true);
    expect(store.state.view?.version).toBe(2);
    expect(editor.history.peek()).toEqual({ label: "remove x", before: doc(["x"]) });
  });

  it("a refused edit changes nothing, shows the message and the conflict, and re-reads the stack", async () => {
    const { store, editor, messages } = setup(view(3, ["x"]));
    const conflict = [{ task: "velocity_limits", row: 8 }];
    const sent = server({
      "PATCH /api/stack/tasks/velocity_limits": () => [422, { message: "stack.levels.0: the hard level is infeasible now", detail: [], conflict }],
      "GET /api/stack": () => [200, view(3, ["x"])],
      "GET /api/solver": () => [200, solver],
    });
    const { api } = await import("../src/api");
    expect(await editor.stack("limit", () => api.patchTask("velocity_limits", { parameters: { limit: 0 } }))).toBe(false);
    expect(messages.error).toHaveBeenCalledOnce();
    expect(store.state.conflict).toEqual({ source: "edit", message: "stack.levels.0: the hard level is infeasible now", rows: conflict });
    expect(store.state.view?.document).toEqual(doc(["x"]));
    expect(editor.history.size).toBe(0);
    expect(sent.map(([k]) => k)).toEqual(["PATCH /api/stack/tasks/velocity_limits", "GET /api/stack", "GET /api/solver"]);
    expect(store.state.busy.size).toBe(0);
  });

  it("undo re-PUTs the previous document whole, and keeps it when the server refuses", async () => {
    const { store, editor } = setup(view(1, ["x"]));
    const { api } = await import("../src/api");
    let refuse = true;
    const sent = server({
      "POST /api/stack/tasks": () => [200, view(2, ["x", "y"])],
      "PUT /api/stack": (body) => (refuse ? [503, { message: "busy", detail: [] }] : [200, { ...view(3, []), document: body }]),
      "GET /api/stack": () => [200, store.state.view],
      "GET /api/solver": () => [200, solver],
    });
    await editor.stack("add y", () => api.addTask(1, { name: "y", type: "regularization" }));
    expect(await editor.undo()).toBe(false);
    expect(editor.history.size).toBe(1);
    refuse = false;
    expect(await editor.undo()).toBe(true);
    expect(editor.history.size).toBe(0);
    expect(store.state.view?.document).toEqual(doc(["x"]));
    expect(sent.filter(([k]) => k === "PUT /api/stack").map(([, b]) => b)).toEqual([doc(["x"]), doc(["x"])]);
  });

  it("two undos clicked at once undo two edits, one after the other", async () => {
    const { store, editor } = setup(view(1, ["x"]));
    const { api } = await import("../src/api");
    const sent = server({
      "POST /api/stack/tasks": addTo(store),
      "PUT /api/stack": (body) => [200, { ...view((store.state.view?.version ?? 0) + 1, []), document: body }],
      "GET /api/stack": () => [200, store.state.view],
      "GET /api/solver": () => [200, solver],
    });
    await editor.stack("add y", () => api.addTask(1, { name: "y", type: "regularization" }));
    await editor.stack("add z", () => api.addTask(1, { name: "z", type: "regularization" }));
    expect(editor.history.size).toBe(2);
    const both = await Promise.all([editor.undo(), editor.undo()]); // the second before the first's reply
    expect(both).toEqual([true, true]);
    expect(sent.filter(([k]) => k === "PUT /api/stack").map(([, b]) => b)).toEqual([doc(["x", "y"]), doc(["x"])]);
    expect(store.state.view?.document).toEqual(doc(["x"]));
    expect(editor.history.size).toBe(0);
  });

  it("edits run in order: each one's undo entry is the document the one before put in force", async () => {
    const { store, editor } = setup(view(1, ["x"]));
    const { api } = await import("../src/api");
    const sent = server({
      "POST /api/stack/tasks": addTo(store),
    });
    const both = await Promise.all([
      editor.stack("add y", () => api.addTask(1, { name: "y", type: "regularization" })),
      editor.stack("add z", () => api.addTask(1, { name: "z", type: "regularization" })), // sent at once
    ]);
    expect(both).toEqual([true, true]);
    expect(sent.map(([k]) => k)).toEqual(["POST /api/stack/tasks", "POST /api/stack/tasks"]);
    expect(store.state.view?.document).toEqual(doc(["x", "y", "z"]));
    expect(editor.history.peek()).toEqual({ label: "add z", before: doc(["x", "y"]) });
  });

  it("an older reply does not replace a newer stack", () => {
    const { store, editor } = setup(view(5, ["new"]));
    editor.takeStack(view(4, ["old"]));
    expect(store.state.view?.version).toBe(5);
  });

  it("does not send anything while the server is down", async () => {
    const { store, editor, messages } = setup(view(1, []));
    store.set({ serverUp: false });
    const sent = server({});
    expect(await editor.stack("x", async () => view(2, []))).toBe(false);
    expect(sent).toEqual([]);
    expect(messages.error).toHaveBeenCalledOnce();
  });
});
